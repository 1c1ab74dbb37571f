"""Distillation recipes: how ``hympc-train distill`` makes the hyMPC networks from a search.

One module each, registered in :data:`hympc_train.registry.RECIPES` and chosen with
``distill.recipe``:

- :mod:`~hympc_train.recipes.paper`: the paper's Algorithm 2, the networks fitted once on the
  search's samples (the default of ``configs/paper.yaml``);
- :mod:`~hympc_train.recipes.dagger`: DAgger (Ross et al. 2011), round k flies the networks
  of round k - 1 on training episodes, an expert labels every state they visit, and the
  networks are fitted again on everything labelled so far. With ``dagger.expert: decider`` the
  expert is the privileged decider (teacher-student, as Learning by Cheating).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hympc_train.config import TrainConfig
from hympc_train.registry import RECIPES


def run_recipe(
    cfg: TrainConfig, data: dict[str, np.ndarray], run_dir: Path, progress: bool
) -> dict[str, Any]:
    """Make the networks of ``run_dir`` with ``cfg.distill.recipe``; its summary."""
    return RECIPES.get(cfg.distill.recipe).load()(cfg, data, Path(run_dir), progress)


__all__ = ["run_recipe"]
