"""The native vector env: N swinging-gate envs stepped together, one batched MPC solve per step.

``gym.make_vec("SwingingGate-v1", num_envs=64)`` returns a :class:`SwingingGateVectorEnv`
(every registered id has it as its ``vector_entry_point``; ``vectorization_mode="sync"`` or
``"async"`` still give Gymnasium's own vector envs over the single env).
"""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from hympc_env.config import EnvConfig, make_config
from hympc_env.envs.infos import flat_infos, merge_infos
from hympc_env.envs.step import PredictorBank, step_envs
from hympc_env.envs.swinging_gate import SwingingGateEnv, SwingingGatesEnv, actions_to_decisions, make_solver
from hympc_env.predictors import MLPPredictor, SharedMLP
from hympc_env.registry import PREDICTORS, resolve
from hympc_env.threads import env_call


class SwingingGateVectorEnv(gym.vector.VectorEnv):
    r"""``num_envs`` copies of :class:`~hympc_env.SwingingGateEnv` (same config) stepped at once.

    Each step solves the N step MPCs in one call of the batched iLQR
    (:func:`hympc_env.fast_mpc.solve_problems`, threads over envs; CasADi solvers solve them
    in turn), each env warm-started from its own previous plan and remembered solutions (the
    solver keeps them per env, :mod:`hympc_env.mpc_problem`); then every env applies its
    input, advances its drone and gates, detects its crossing, and is rewarded exactly as the
    single env (the same code: :meth:`SwingingGateEnv.step` is this with N = 1).

    **Equality.** With the ``oracle`` or ``constant_velocity`` predictor, env i reproduces the
    single env reset with the same seed (``seed + i`` for ``reset(seed=seed)``) step for step,
    across autoresets, whatever N (``tests/test_vector_env.py``).

    **Gate prediction across envs.** With ``predictor="mlp"`` one predictor per gate is shared
    by the N envs (:class:`~hympc_env.predictors.SharedMLP`): it predicts for all envs in one
    batched roll-out and learns, once per step, from the N newest transitions together. It
    starts from the single env's initial network (``predictor_seed``, or ``predictor_path``)
    and returns to it on ``reset(seed=...)``, as the single env's does; autoresets keep what it
    learned. Its learning depends on N and the envs' order, so the mlp vector env of N
    reproduces itself (same seed, same N), not N single envs. With ``cold_predictor`` (levels
    2 and 4: every episode starts untrained) or ``share_predictor=False`` each env keeps its
    own predictors, and env i is again exactly the single env.

    **Autoreset.** ``autoreset_mode`` is Gymnasium's ``NextStep`` by default (the step after an
    episode ends resets that env, ignores its action and returns reward 0) or ``SameStep``
    (the ending step resets at once; the last observation and info are in
    ``info["final_obs"]``, ``info["final_info"]``), declared in ``metadata["autoreset_mode"]``.
    ``max_episode_steps`` (the registered time limit, passed by ``gym.make_vec``) truncates.

    **Spaces, info, rendering.** The single env's spaces batched: actions (N, 2) in [-1, 1],
    observations (N, 20) float32. Infos are the single env's keys as arrays with Gymnasium's
    ``_key`` masks (a key present for some envs only, e.g. ``traversal_error_m``, is masked),
    numeric and boolean arrays only by default, as RL libraries that turn infos into tensors
    need them (``flat_infos=True``: ``reward_terms/time`` ... instead of a nested dict, no
    ``mpc_status`` strings); ``flat_infos=False`` gives every key as Gymnasium's
    ``SyncVectorEnv`` would merge it.
    ``render()`` returns one frame per env; ``call``, ``get_attr`` and ``set_attr`` reach the
    single envs as in Gymnasium's ``SyncVectorEnv``. A NaN or infinite action raises
    ``ValueError`` naming the env.

    **Copies.** The env pickles and deep-copies with every predictor (the shared mlp's
    weights, optimiser, normalisers and replay memory travel); the copy continues exactly as
    the original would.

    Every :class:`~hympc_env.EnvConfig` field is a keyword argument, as for ``gym.make``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}
    env_class: type[SwingingGateEnv] = SwingingGateEnv

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        config: EnvConfig | None = None,
        env_id: str | None = None,
        share_predictor: bool = True,
        flat_infos: bool = True,
        **kwargs: Any,
    ) -> None:
        if not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"autoreset_mode must be 'NextStep' or 'SameStep', got {autoreset_mode!r}"
            ) from None
        if mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode 'Disabled' is not supported: use 'NextStep' or 'SameStep'")
        if max_episode_steps is not None and max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be positive, got {max_episode_steps!r}")
        self.num_envs = int(num_envs)
        self.max_episode_steps = max_episode_steps
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.render_mode = render_mode
        self.flat_infos = bool(flat_infos)
        """Infos of numeric and boolean arrays only (:func:`~hympc_env.envs.infos.flat_infos`)."""
        self.cfg = make_config(config, **self._default_kwargs(kwargs))
        self._build(env_id, share_predictor)

    @env_call
    def _build(self, env_id: str | None, share_predictor: bool) -> None:
        """The envs, their solver and shared predictors (in the env's threads and grad mode)."""
        cfg, render_mode = self.cfg, self.render_mode
        self.mpc = make_solver(cfg, problems=self.num_envs)
        first = self.env_class(render_mode=render_mode, config=cfg, env_id=env_id, mpc=self.mpc, slot=0)
        self.shared: list[SharedMLP] = []
        mlps = all(isinstance(p, MLPPredictor) for p in first.predictors)
        if share_predictor and mlps and not first.cfg.cold_predictor:
            self.shared = [SharedMLP(p, self.num_envs) for p in first.predictors]
            first.use_predictors([s.views[0] for s in self.shared])
        self._shared_initial = [copy.deepcopy(s.predictor.state_dict()) for s in self.shared]
        batch = PREDICTORS.get(first.cfg.predictor).batch
        self.bank = PredictorBank(self.shared, batch=None if batch is None else resolve(batch))
        """Predicts the next gate of all envs at once (:mod:`hympc_env.envs.step`)."""
        first.bank = self.bank
        self.envs: list[SwingingGateEnv] = [first]
        for i in range(1, self.num_envs):
            self.envs.append(
                self.env_class(
                    render_mode=render_mode,
                    config=cfg,
                    env_id=env_id,
                    mpc=self.mpc,
                    slot=i,
                    predictors=[s.views[i] for s in self.shared] if self.shared else None,
                    bank=self.bank,
                )
            )
        self.cfg = first.cfg
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._was_reset = False

    @staticmethod
    def _default_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
        return kwargs

    # --- Gymnasium API -------------------------------------------------------------------------
    @env_call
    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env: env i with ``seed + i`` (an int), ``seed[i]`` (a list) or no seed.

        With a seed, shared mlp predictors return to their initial state (as the single
        env's). ``options`` go to every env (:meth:`SwingingGateEnv.reset`)."""
        super().reset(seed=seed if isinstance(seed, int | None) else None)
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset needs {self.num_envs} seeds (one per env), got {len(seeds)}")
        if seed is not None:
            for shared, initial in zip(self.shared, self._shared_initial, strict=True):
                shared.flush()
                shared.predictor.load_state_dict(copy.deepcopy(initial))
        observations, items = [], []
        for i, env in enumerate(self.envs):
            obs, info = env.reset(seed=seeds[i], options=options)
            observations.append(obs)
            items.append((i, info))
        self._autoreset[:] = False
        self._elapsed[:] = 0
        self._was_reset = True
        return np.stack(observations), self._infos(items)

    @env_call
    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control step of every env; returns arrays (N, ...) and the infos' dict."""
        if not self._was_reset:
            raise RuntimeError("call reset() before step()")
        lam, t_p, clipped = self._decisions(actions, self.num_envs)
        n = self.num_envs
        obs = np.empty((n, *self.single_observation_space.shape), dtype=np.float32)
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        items: list[tuple[int, dict[str, Any]]] = []  # (env, info) in _add_info's order
        resetting = self._autoreset if self.autoreset_mode == AutoresetMode.NEXT_STEP else np.zeros(n, bool)
        for i in np.flatnonzero(resetting):
            obs[i], info = self.envs[i].reset()
            self._elapsed[i] = 0
            items.append((int(i), info))
        active = np.flatnonzero(~resetting)
        for i, (o, r, te, tr, info) in zip(active, self._step_active(active, lam, t_p, clipped), strict=True):
            if self.autoreset_mode == AutoresetMode.SAME_STEP and (te or tr):
                items.append((int(i), {"final_obs": o, "final_info": info}))
                o, info = self.envs[i].reset()
                self._elapsed[i] = 0
            obs[i], rewards[i], terminated[i], truncated[i] = o, r, te, tr
            items.append((int(i), info))
        self._autoreset = terminated | truncated
        return obs, rewards, terminated, truncated, self._infos(items)

    def _infos(self, items: list[tuple[int, dict[str, Any]]]) -> dict[str, Any]:
        """The envs' infos ``(env, info)`` as Gymnasium's dict of arrays (flat by default)."""
        infos = merge_infos(self.num_envs, items)
        return flat_infos(infos) if self.flat_infos else infos

    def _decisions(self, actions: Any, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(lambda, t_p, clipped)`` (n,) of n actions, validated as the single env does."""
        raw = np.asarray(actions, dtype=np.float64)
        if raw.shape != (n, 2):
            raise ValueError(f"actions must have shape ({n}, 2), got {raw.shape}")
        bad = np.flatnonzero(~np.all(np.isfinite(raw), axis=1))
        if bad.size:
            raise ValueError(
                f"actions must be finite: env(s) {bad.tolist()} got {raw[bad].tolist()} (NaN or infinite)"
            )
        lam, t_p = actions_to_decisions(raw, self.cfg.prediction_horizon_s)
        return lam, t_p, np.any(np.abs(raw) > 1.0, axis=1)

    def _step_active(
        self, active: np.ndarray, lam: np.ndarray, t_p: np.ndarray, clipped: np.ndarray
    ) -> list[tuple]:
        """Step the envs ``active`` (decisions indexed by env) in one :func:`step_envs`
        (predict, cost terms, solve, simulate, then each env's gates, task and observation);
        ``(obs, reward, terminated, truncated, info)`` per env, with the time limit."""
        out = step_envs(
            [self.envs[i] for i in active], self.mpc, self.bank, lam[active], t_p[active], clipped[active]
        )
        for row, i in enumerate(active):
            o, r, te, tr, info = out[row]
            self._elapsed[i] += 1
            tr = tr or (self.max_episode_steps is not None and self._elapsed[i] >= self.max_episode_steps)
            out[row] = (o, r, te, tr, info)
        return out

    # --- per-env episodes (hympc-train eval flies its seeds through these) ------------------------
    @env_call
    def reset_env(self, index: int, seed: int | None = None, options: dict[str, Any] | None = None):
        """Reset env ``index`` alone now (``(obs, info)`` of the single env); the others keep
        flying. For callers that give every episode its own seed (evaluation)."""
        obs, info = self.envs[index].reset(seed=seed, options=options)
        self._elapsed[index] = 0
        self._autoreset[index] = False
        self._was_reset = True
        return obs, info

    @env_call
    def step_envs(self, indices: Any, actions: Any) -> list[tuple]:
        """Step only the envs ``indices`` with ``actions`` (len, 2), without autoreset:
        ``(obs, reward, terminated, truncated, info)`` of each, as the single env's ``step``
        returns them (truncated at ``max_episode_steps``). An env whose episode ended must be
        :meth:`reset_env` before it is stepped again."""
        indices = np.asarray(indices, dtype=np.int64).reshape(-1)
        fresh = [int(i) for i in indices if not self.envs[i].started]
        if fresh:
            raise RuntimeError(f"env(s) {fresh} were never reset; call reset() or reset_env() first")
        ended = [int(i) for i in indices if self.envs[i].ended or self._autoreset[i]]
        if ended:
            raise RuntimeError(f"env(s) {ended} ended their episode; call reset_env() first")
        lam, t_p, clipped = np.zeros(self.num_envs), np.zeros(self.num_envs), np.zeros(self.num_envs, bool)
        lam[indices], t_p[indices], clipped[indices] = self._decisions(actions, indices.size)
        out = self._step_active(indices, lam, t_p, clipped)
        for i, result in zip(indices, out, strict=True):
            self._autoreset[i] = result[2] or result[3]
        return out

    def render(self) -> tuple[np.ndarray | None, ...] | None:
        """One RGB frame per env (``render_mode="rgb_array"``), as Gymnasium's own vector envs
        return them (``gymnasium.wrappers.vector.RecordVideo`` tiles them); None without a
        render mode."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        return tuple(env.render() for env in self.envs)

    # --- attributes of the single envs (Gymnasium's SyncVectorEnv interface) -----------------------
    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call method ``name`` of every single env with the same arguments (or read attribute
        ``name`` if it is not callable); one result per env."""
        results = []
        for env in self.envs:
            value = env.get_wrapper_attr(name)
            results.append(value(*args, **kwargs) if callable(value) else value)
        return tuple(results)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Attribute ``name`` of every single env."""
        return tuple(env.get_wrapper_attr(name) for env in self.envs)

    def set_attr(self, name: str, values: list[Any] | tuple[Any, ...] | Any) -> None:
        """Set attribute ``name`` of every single env: ``values`` one per env (a list or tuple
        of ``num_envs``), or one value for all."""
        if not isinstance(values, list | tuple):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(
                f"set_attr({name!r}) needs {self.num_envs} values (one per env), got {len(values)}"
            )
        for env, value in zip(self.envs, values, strict=True):
            env.set_wrapper_attr(name, value)

    def close(self, **kwargs: Any) -> None:
        for env in getattr(self, "envs", []):
            env.close()
        super().close(**kwargs)


class SwingingGatesVectorEnv(SwingingGateVectorEnv):
    """The vector env of ``SwingingGates-v1`` (and -v0): three gates; see :class:`SwingingGateVectorEnv`."""

    env_class = SwingingGatesEnv

    @staticmethod
    def _default_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
        return {"n_gates": 3, **kwargs}


__all__ = ["SwingingGateVectorEnv", "SwingingGatesVectorEnv"]
