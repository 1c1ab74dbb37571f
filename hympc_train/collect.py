"""``hympc-train search``: Algorithm 2's data collection with Algorithm 1 at every step.

Episodes ``0, 1, 2, ...`` (seeds from :func:`~hympc_train.rollout.episode_seed`) are flown
with :class:`~hympc_train.policies.GaussianSearchPolicy`; every control step stores
``(o_t, lambda_t, t_p, t)`` with the episode id, seed and outcome. Each finished episode is
written as one chunk, in episode order, until the budget of samples is reached; the last
episode is cut so that the dataset holds exactly the budget. ``resume`` continues after the
last complete chunk: finished episodes are never recomputed, so nothing is lost or duplicated.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from pathlib import Path

from hympc_train import jsonio
from hympc_train.config import TrainConfig
from hympc_train.dataset import ChunkedDataset
from hympc_train.env_setup import env_id_for, prepare_gate_predictor
from hympc_train.parallel import EpisodeJob, check_backend, run_episodes
from hympc_train.policies import PolicySpec
from hympc_train.progress import progress_bar
from hympc_train.rollout import episode_seed
from hympc_train.tb_log import EventLog


def collect(
    cfg: TrainConfig,
    run_dir: Path,
    workers: int | None = None,
    backend: str | None = None,
    address: str | None = None,
) -> dict:
    """Collect (or continue collecting) the dataset of ``run_dir``; returns a summary.

    ``workers``, ``backend`` and ``address`` default to ``search.workers``, ``run.backend``
    and ``run.ray_address`` (see :func:`hympc_train.parallel.run_tasks`).
    """
    start = time.perf_counter()
    workers = cfg.search.workers if workers is None else workers
    backend = cfg.run.backend if backend is None else backend
    address = cfg.run.ray_address if address is None else address
    check_backend(backend)
    dataset = ChunkedDataset(run_dir / "data")
    counts = dataset.counts()
    have = sum(counts.values())
    budget = cfg.search.budget_samples
    next_episode = max(counts) + 1 if counts else 0
    predictor_path = prepare_gate_predictor(cfg, run_dir)
    env_kwargs = {**dataclasses.asdict(cfg.env), "predictor_path": predictor_path}
    job = EpisodeJob(
        env_id=env_id_for(cfg),
        env_kwargs=env_kwargs,
        policy=PolicySpec("hympc-gaussian", search=cfg.search),
        record_samples=True,
    )
    episodes = ((k, episode_seed(cfg.seed, k)) for k in itertools.count(next_episode))
    log = run_dir / "episodes.jsonl"
    with progress_bar(cfg.run.progress) as bar, EventLog(run_dir, "search") as events:
        task = bar.add_task("samples", total=budget, completed=min(have, budget))
        if have < budget:
            for result in run_episodes(job, episodes, workers, backend, address):
                n = result.summary()["samples"]
                keep = min(n, budget - have)
                arrays = {k: v[:keep] for k, v in result.samples.items()}
                dataset.append(result.episode, arrays)
                have += keep
                with log.open("a") as f:
                    f.write(jsonio.dumps({**result.summary(), "kept": keep}) + "\n")
                events.scalars(result.episode, {f"search/{k}": v for k, v in result.summary().items()})
                bar.update(task, completed=have)
                if have >= budget:
                    break
    summary = {
        "samples": have,
        "budget": budget,
        "episodes": len(dataset.chunks()),
        "wall_s": time.perf_counter() - start,
        "workers": workers,
        "backend": backend,
    }
    (run_dir / "search_summary.json").write_text(jsonio.dumps(summary, indent=2))
    return summary
