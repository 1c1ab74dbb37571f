"""``hympc-train eval``: fly E seeded episodes with a policy and report the paper's metrics.

Every policy flies the same episodes (seeds from ``eval.seed``). Metrics (SPEC section 3):
success rate (every gate crossed with traversal error < 0.4 m), mean and std traversal error
over crossed gates (m), mean traversal time of the first gate over successful episodes (s),
MPC failures, and wall time per decision (s). Written to ``eval_episodes.jsonl``,
``eval_summary.json`` and ``eval_summary.md`` in the run folder.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

import numpy as np

from hympc_env.registry import learns
from hympc_train import jsonio
from hympc_train.config import TrainConfig
from hympc_train.env_setup import env_id_for, gate_predictor_path
from hympc_train.parallel import EpisodeJob, check_backend, run_episodes
from hympc_train.policies import PolicySpec, make_policy, policy_env_overrides
from hympc_train.progress import progress_bar
from hympc_train.rollout import EpisodeResult, episode_seed, run_episodes_vector
from hympc_train.stats import episode_returns, mean_fields, wilson_interval


def summarize(results: list[EpisodeResult], seed: int = 0) -> dict[str, Any]:
    """Aggregate metrics of a list of episodes, with the levels experiment's 95 % intervals:
    Wilson for the success rate (``success_lo``, ``success_hi``), a percentile bootstrap
    (2000 resamples, ``seed``) for the mean error over crossed gates, the mean time of the
    successful episodes and the mean episode return (``*_lo``, ``*_hi``). A mean over no
    values is NaN (written as null, :mod:`hympc_train.jsonio`)."""
    errors = np.array([r.gate_errors_m for r in results], dtype=float)  # (E, n_gates)
    times = np.array([r.gate_times_s for r in results], dtype=float)
    success = np.array([r.success for r in results])
    crossed = np.isfinite(errors)
    per_gate = []
    for g in range(errors.shape[1]):
        ok = np.array([r.gate_success[g] for r in results])
        per_gate.append(
            {
                "gate": g,
                "success_rate": float(ok.mean()),
                "error_mean_m": float(errors[crossed[:, g], g].mean())
                if crossed[:, g].any()
                else float("nan"),
                "error_std_m": float(errors[crossed[:, g], g].std()) if crossed[:, g].any() else float("nan"),
                "time_mean_s": float(times[ok, g].mean()) if ok.any() else float("nan"),
            }
        )
    flat = errors[crossed]
    returns = episode_returns(results)
    success_lo, success_hi = wilson_interval(int(success.sum()), len(results))
    return {
        "policy": results[0].policy if results else "",
        "episodes": len(results),
        "success_rate": float(success.mean()) if results else float("nan"),
        "success_lo": success_lo,
        "success_hi": success_hi,
        **mean_fields(flat, "error", "_m", seed),
        "error_std_m": float(flat.std()) if flat.size else float("nan"),
        **mean_fields(times[success, 0] if results else [], "time", "_s", seed),
        **mean_fields(returns, "return", seed=seed),
        "return_std": float(returns.std()) if returns.size else float("nan"),
        "mpc_failures": int(sum(r.mpc_failures for r in results)),
        "crashes": int(sum(r.crash for r in results)),
        "decision_wall_s": float(np.mean([r.decision_wall_s for r in results])) if results else float("nan"),
        "episode_wall_s": float(np.mean([r.wall_s for r in results])) if results else float("nan"),
        "per_gate": per_gate,
    }


def _interval(lo: float, hi: float, scale: float = 1.0, digits: int = 0) -> str:
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return ""
    return f" [{scale * lo:.{digits}f}, {scale * hi:.{digits}f}]"


def markdown_row(s: dict[str, Any]) -> str:
    """One row of :data:`MARKDOWN_HEADER`: success and mean return with their 95 % intervals."""
    return (
        f"| {s['policy']} | {s['episodes']} | {100 * s['success_rate']:.0f} %"
        f"{_interval(s['success_lo'], s['success_hi'], 100)} | {s['error_mean_m']:.3f} "
        f"| {s['error_std_m']:.3f} | {s['time_mean_s']:.2f} | {s['return_mean']:.2f}"
        f"{_interval(s['return_lo'], s['return_hi'], digits=2)} | {s['mpc_failures']} | "
        f"{1e3 * s['decision_wall_s']:.1f} |"
    )


MARKDOWN_HEADER = (
    "| policy | episodes | success [95 % CI] | error mean (m) | error std (m) | time (s) "
    "| return [95 % CI] | MPC failures | ms per decision |\n"
    "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
)


def episode_job(
    cfg: TrainConfig,
    policy: str,
    predictor_path: str | None,
    checkpoint: str | None = None,
    env_overrides: dict[str, Any] | None = None,
    reset_options: dict[str, Any] | None = None,
    record_trace: bool = False,
    agent: str | None = None,
    constant: tuple[float, float] | None = None,
) -> EpisodeJob:
    """The job of flying ``policy`` in the env of ``cfg`` (plus the policy's and the caller's
    env overrides), loading the pre-trained mlp gate predictor from ``predictor_path``."""
    overrides = {**policy_env_overrides(policy), **(env_overrides or {})}
    env_kwargs = {**dataclasses.asdict(cfg.env), **overrides, "predictor_path": predictor_path}
    if not learns(env_kwargs["predictor"]):
        env_kwargs["predictor_path"] = None
    spec = PolicySpec(
        policy,
        search=cfg.search,
        checkpoint=checkpoint,
        tp_grid_step_s=cfg.eval.tp_grid_step_s,
        agent=agent,
        constant=constant if constant is not None else cfg.eval.constant_decision,
    )
    env_id = env_id_for(cfg, int(env_kwargs.get("n_gates", cfg.env.n_gates)))
    return EpisodeJob(
        env_id, env_kwargs, spec, record_trace=record_trace, reset_options=dict(reset_options or {})
    )


def _episodes(cfg: TrainConfig, job, seeds, workers: int, backend: str, address: str | None):
    """The episodes' results, in order: in one native vector env of ``eval.vector_envs`` envs
    when that is set (and the job records no trace and runs locally), else per worker."""
    if cfg.eval.vector_envs > 0 and not job.record_trace and backend == "local":
        return run_episodes_vector(
            job.env_id,
            job.env_kwargs,
            lambda: make_policy(job.policy),
            seeds,
            cfg.eval.vector_envs,
            reset_options=job.reset_options or None,
        )
    return run_episodes(job, seeds, workers, backend, address)


def evaluation_seeds(cfg: TrainConfig, episodes: int) -> list[tuple[int, int]]:
    """``(episode, seed)`` of the evaluation episodes: the same for every policy."""
    return [(k, episode_seed(cfg.eval.seed, k)) for k in range(episodes)]


def evaluate(
    cfg: TrainConfig,
    run_dir: Path,
    policy: str,
    checkpoint: str | None = None,
    gate_predictor: str | None = None,
    episodes: int | None = None,
    workers: int | None = None,
    env_overrides: dict[str, Any] | None = None,
    record_trace: bool = False,
    agent: str | None = None,
    backend: str | None = None,
    address: str | None = None,
) -> tuple[dict[str, Any], list[EpisodeResult]]:
    """Fly the evaluation episodes with ``policy``; write and return the summary.

    ``policy="agent"`` flies the outside agent ``agent`` (:mod:`hympc_train.agents`); its
    files are named after :func:`~hympc_train.agents.agent_label`. ``workers``, ``backend``
    and ``address`` default to ``eval.workers``, ``run.backend`` and ``run.ray_address``.
    """
    start = time.perf_counter()
    n_episodes = cfg.eval.episodes if episodes is None else episodes
    workers = cfg.eval.workers if workers is None else workers
    backend = cfg.run.backend if backend is None else backend
    address = cfg.run.ray_address if address is None else address
    check_backend(backend)
    overrides = {**policy_env_overrides(policy), **(env_overrides or {})}
    predictor_path = None
    if learns(overrides.get("predictor", cfg.env.predictor)):
        predictor_path = gate_predictor_path(cfg, run_dir, gate_predictor)
    job = episode_job(
        cfg, policy, predictor_path, checkpoint, env_overrides, record_trace=record_trace, agent=agent
    )
    label = policy
    if policy == "agent":
        from hympc_train.agents import agent_label, safe_filename

        if agent is None:
            raise ValueError("policy 'agent' needs an agent spec")
        label = safe_filename(agent_label(agent))
    seeds = evaluation_seeds(cfg, n_episodes)
    results = []
    log = run_dir / f"eval_episodes_{label}.jsonl"
    with progress_bar(cfg.run.progress) as bar, log.open("w") as f:
        task = bar.add_task(f"eval {label}", total=n_episodes)
        for result in _episodes(cfg, job, seeds, workers, backend, address):
            results.append(result)
            f.write(jsonio.dumps(result.summary()) + "\n")
            f.flush()
            bar.update(task, completed=len(results))
    summary = summarize(results)
    summary["wall_s"] = time.perf_counter() - start
    summary["workers"] = workers
    summary["backend"] = backend
    summary["checkpoint"] = checkpoint
    summary["agent"] = agent
    (run_dir / f"eval_summary_{label}.json").write_text(jsonio.dumps(summary, indent=2))
    (run_dir / f"eval_summary_{label}.md").write_text(MARKDOWN_HEADER + "\n" + markdown_row(summary) + "\n")
    return summary, results
