"""The paper's recipe (Algorithm 2, lines 9-10): the networks fitted once, by MSE, on the
decisions Algorithm 1 took during the search (:func:`hympc_train.distill.train_policy_networks`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hympc_train.config import TrainConfig
from hympc_train.distill import distill_run


def run(cfg: TrainConfig, data: dict[str, np.ndarray], run_dir: Path, progress: bool) -> dict[str, Any]:
    """``run_dir/policy.pt`` from the search's ``data``; the distillation's result."""
    return distill_run(cfg, data, run_dir, progress).to_dict()


__all__ = ["run"]
