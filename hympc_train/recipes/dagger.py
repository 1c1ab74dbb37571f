"""The ``dagger`` recipe: labels on the networks' own states (DAgger, Ross et al. 2011).

Round 0 fits the networks on the search's samples, as the paper does (with the ``decider``
as the expert, whose labels would contradict the search's, on ``labels_per_round`` states of
the expert's own flights instead: behaviour cloning of the teacher). Round k (1..R) flies
the networks of round k - 1 on training episodes of its own seeds, the expert flying a share
``beta ** k`` of the steps (:class:`~hympc_train.recipes.dagger_policy.DaggerMixPolicy`);
the expert labels every state visited (``labels_per_round`` of them, whole episodes, the
last one cut); the networks of round k are fitted on the search's samples and every round's
labels so far. The run folder holds one folder per round::

    round_0/policy.pt, distill_metrics.csv, ...     the networks fitted on the search's data
    round_1/labels/episode_*.npz, episodes.jsonl    the expert's labels, one chunk per episode
    round_1/policy.pt, ...                          the networks fitted on everything so far
    ...
    policy.pt                                       the last round's networks
    dagger_summary.json                             per round: labels, flights, losses, noise

**Resume.** Every step is kept as it ends: a round's labels episode by episode (a killed
round continues after its last complete episode; nothing labelled is lost), its networks
when their fit ends. ``hympc-train distill --resume RUN`` skips what is there. Episodes,
labels and fits are seeded, so a resumed run ends with the networks an uninterrupted one
makes, byte for byte.

**Seeds.** Round k's episode j is reset with :func:`~hympc_train.rollout.episode_seed`
``(seed, k * 1_000_000 + j)``: other episodes than the search's (``(seed, j)``) and the
evaluation's (``eval.seed``).
"""

from __future__ import annotations

import dataclasses
import itertools
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np

from hympc_train import jsonio
from hympc_train.config import SearchConfig, TrainConfig
from hympc_train.dataset import ChunkedDataset, load_dataset, target_spread
from hympc_train.distill import CHECKPOINT_NAME, fit_networks
from hympc_train.env_setup import env_id_for, prepare_gate_predictor
from hympc_train.nn_policy import embed_ensemble, save_checkpoint
from hympc_train.parallel import EpisodeJob, run_episodes
from hympc_train.policies import PolicySpec
from hympc_train.progress import progress_bar
from hympc_train.rollout import episode_seed

ROUND_EPISODES = 1_000_000
"""Episode ids of round k start at ``k * ROUND_EPISODES`` (their seeds are the round's own)."""
SUMMARY_NAME = "dagger_summary.json"
KEYS = ("obs", "lam", "t_p", "t", "episode", "seed", "success", "traversal_error_m")
"""The arrays a round's labels share with the search's samples (what the fit reads)."""


def expert_search(cfg: TrainConfig) -> SearchConfig:
    """Algorithm 1 as the expert labels with it: the flight's search, with the label budget."""
    return dataclasses.replace(
        cfg.search, n_samples=cfg.dagger.expert_n_samples, max_iters=cfg.dagger.expert_max_iters
    )


def round_beta(cfg: TrainConfig, k: int) -> float:
    """The share of round ``k``'s steps that the expert flies."""
    return float(cfg.dagger.beta**k)


def _concat(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    return {key: np.concatenate([np.asarray(p[key]) for p in parts]) for key in KEYS}


def _fit(cfg: TrainConfig, data: dict[str, np.ndarray], out: Path, progress: bool) -> dict[str, Any]:
    """The round's networks in ``out`` (kept when their checkpoint is there already)."""
    if (out / CHECKPOINT_NAME).is_file() and (out / "fit.json").is_file():
        return jsonio.strict_loads((out / "fit.json").read_text())
    result = fit_networks(
        data, cfg.distill, seed=cfg.seed, out_dir=out, prediction_horizon_s=cfg.env.prediction_horizon_s,
        progress=progress,
    )  # fmt: skip
    fit = {
        "samples": int(len(data["lam"])),
        "best_epoch_lambda": result.best_epoch_lambda,
        "best_epoch_tp": result.best_epoch_tp,
        "losses": result.losses,
        "targets": result.targets,
        "wall_s": result.wall_time_s,
    }
    (out / "fit.json").write_text(jsonio.dumps(fit, indent=2))
    return fit


def label_round(
    cfg: TrainConfig, k: int, student: Path | None, out: Path, predictor_path: str | None, progress: bool
) -> dict[str, Any]:
    """Round ``k``'s labels in ``out/labels`` (continued after the last complete episode); no
    ``student``: the expert flies every step."""
    dataset = ChunkedDataset(out / "labels")
    counts = dataset.counts()
    have, budget = sum(counts.values()), cfg.dagger.labels_per_round
    first = k * ROUND_EPISODES
    next_episode = max(counts) + 1 if counts else first
    spec = PolicySpec(
        "dagger-mix",
        search=expert_search(cfg),
        checkpoint=None if student is None else str(student),
        expert=cfg.dagger.expert,
        beta=round_beta(cfg, k),
        label_searches=cfg.dagger.label_searches,
    )
    job = EpisodeJob(
        env_id=env_id_for(cfg),
        env_kwargs={**dataclasses.asdict(cfg.env), "predictor_path": predictor_path},
        policy=spec,
        record_samples=True,
    )
    episodes = ((j, episode_seed(cfg.seed, j)) for j in itertools.count(next_episode))
    log = out / "episodes.jsonl"
    start = time.perf_counter()
    with progress_bar(progress) as bar:
        task = bar.add_task(f"round {k} labels", total=budget, completed=min(have, budget))
        if have < budget:
            for result in run_episodes(
                job, episodes, cfg.dagger.workers, cfg.run.backend, cfg.run.ray_address
            ):
                keep = min(result.summary()["samples"], budget - have)
                dataset.append(result.episode, {key: v[:keep] for key, v in result.samples.items()})
                have += keep
                with log.open("a") as f:
                    f.write(jsonio.dumps({**result.summary(), "kept": keep}) + "\n")
                bar.update(task, completed=have)
                if have >= budget:
                    break
    flights = [jsonio.strict_loads(line) for line in log.read_text().splitlines()] if log.is_file() else []
    labels = load_dataset(out / "labels")
    return {
        "labels": have,
        "episodes": len(flights),
        "flight_success": float(np.mean([f["success"] for f in flights])) if flights else float("nan"),
        "expert_share": float(np.mean(labels["expert_flew"])) if "expert_flew" in labels else float("nan"),
        "label_sigma": float(np.mean(labels["label_sigma"])) if "label_sigma" in labels else float("nan"),
        "wall_s_this_call": time.perf_counter() - start,
    }


def run(cfg: TrainConfig, data: dict[str, np.ndarray], run_dir: Path, progress: bool) -> dict[str, Any]:
    """Rounds 0..R of the recipe in ``run_dir`` (see the module's docstring); its summary."""
    started = time.perf_counter()
    predictor_path = prepare_gate_predictor(cfg, run_dir)
    if cfg.dagger.expert == "search":
        parts = [{key: np.asarray(data[key]) for key in KEYS}]
        flown = {"labels": int(len(data["lam"])), "source": "search"}
    else:  # another expert's labels would contradict the search's: round 0 is its own flights
        flown = {
            **label_round(cfg, 0, None, run_dir / "round_0", predictor_path, progress),
            "source": "expert",
        }
        parts = [{key: v for key, v in load_dataset(run_dir / "round_0" / "labels").items() if key in KEYS}]
    rounds = [{"round": 0, "beta": 1.0, **flown, **_fit(cfg, parts[0], run_dir / "round_0", progress)}]
    for k in range(1, cfg.dagger.rounds + 1):
        out = run_dir / f"round_{k}"
        student = run_dir / f"round_{k - 1}" / CHECKPOINT_NAME
        flown = label_round(cfg, k, student, out, predictor_path, progress)
        parts.append({key: v for key, v in load_dataset(out / "labels").items() if key in KEYS})
        rounds.append(
            {"round": k, "beta": round_beta(cfg, k), **flown, **_fit(cfg, _concat(parts), out, progress)}
        )
    last = run_dir / f"round_{cfg.dagger.rounds}" / CHECKPOINT_NAME
    # the last round's networks, an ensemble's members inside (their files are in round_k/)
    if cfg.distill.ensemble > 1:
        save_checkpoint(embed_ensemble(last), run_dir / CHECKPOINT_NAME)
    else:
        shutil.copyfile(last, run_dir / CHECKPOINT_NAME)
    summary = {
        "recipe": "dagger",
        "expert": cfg.dagger.expert,
        "rounds": rounds,
        "label_noise": target_spread(_concat(parts), cfg.env.prediction_horizon_s),
        "checkpoint": str(run_dir / CHECKPOINT_NAME),
        "wall_s_this_call": time.perf_counter() - started,
    }
    (run_dir / SUMMARY_NAME).write_text(jsonio.dumps(summary, indent=2))
    return summary


__all__ = ["ROUND_EPISODES", "expert_search", "label_round", "round_beta", "run"]
