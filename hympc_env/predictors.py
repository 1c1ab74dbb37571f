"""Gate predictors (SPEC section 5): observe gate states as they happen, predict the future.

Every predictor has the same interface: :meth:`GatePredictor.reset` at the start of an
episode with the first observed gate state, :meth:`GatePredictor.observe` for each new state
(one ``dt`` after the previous), and :meth:`GatePredictor.predict` returning the predicted
gate states at ``0, dt, ..., n dt`` (row 0 is the current observation). A predictor with
``knows_truth`` (the oracle) is given the true pose and the gate model's internal state;
the others see the poses the controller sees (with the level's sensing noise).

- :class:`MLPPredictor` (hyMPC): ``f_w(x_{t-d}, x_t) -> x_{t+d}``, two hidden layers of ELU
  units trained online (Adam) on the one-step error each time a state arrives, rolled out
  recursively. It predicts the normalised increment ``x_{t+d} - x_t``; input and output
  normalisers are running statistics. Its weights, normalisers and replay memory persist
  across episodes (the gate's physics stay the same) and can be saved and loaded.
- :class:`OraclePredictor` (high-MPC, known dynamics): integrates the true gate model.
- :class:`ConstantVelocityPredictor`: position moves with the current velocity, orientation fixed.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from hympc_env.gate_models import GateModel
from hympc_env.grad_mode import in_own_grad_mode
from hympc_env.mlp_kernels import bias_elu, welford_rows
from hympc_env.thread_choice import ThreadChoice
from hympc_env.validation import first_line


class GatePredictor(Protocol):
    """What the env needs from a gate predictor."""

    knows_truth: bool
    """Whether the env gives it the true pose and model state (``oracle``) instead of the observed pose."""

    def reset(self, gate_state: np.ndarray, model_state: np.ndarray | None = None) -> None:
        """Start a new episode at the observed ``gate_state`` (10,)."""

    def observe(self, gate_state: np.ndarray, model_state: np.ndarray | None = None) -> None:
        """A new gate state arrived, ``dt`` after the previous one (``model_state``: the
        gate model's internal state, given to predictors that know the truth)."""

    def predict(self, n_steps: int) -> np.ndarray:
        """Predicted states (n_steps + 1, 10) at ``0, dt, ..., n_steps dt`` from now."""


def _normalize_quat(states: np.ndarray) -> np.ndarray:
    q = states[..., 6:10]
    states[..., 6:10] = q / np.maximum(np.linalg.norm(q, axis=-1, keepdims=True), 1e-12)
    return states


class ConstantVelocityPredictor:
    """Naive extrapolation: ``p(t) = p_0 + v_0 t``, velocity and orientation held."""

    knows_truth = False

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self._current: np.ndarray | None = None

    def reset(self, gate_state: np.ndarray, model_state: np.ndarray | None = None) -> None:
        self._current = np.array(gate_state, dtype=np.float64)

    def observe(self, gate_state: np.ndarray, model_state: np.ndarray | None = None) -> None:
        self._current = np.array(gate_state, dtype=np.float64)

    def predict(self, n_steps: int) -> np.ndarray:
        assert self._current is not None, "call reset() first"
        times = self.dt * np.arange(n_steps + 1)
        out = np.tile(self._current, (n_steps + 1, 1))
        out[:, 0:3] += times[:, None] * self._current[3:6]
        return out

    @staticmethod
    def predict_many(predictors: list[ConstantVelocityPredictor], n_steps: int) -> np.ndarray:
        """:meth:`predict` of many predictors (same ``dt``) at once: (len, n_steps + 1, 10)."""
        current = np.stack([p._current for p in predictors])
        times = predictors[0].dt * np.arange(n_steps + 1)
        out = np.repeat(current[:, None, :], n_steps + 1, axis=1)
        out[:, :, 0:3] += times[None, :, None] * current[:, None, 3:6]
        return out


class OraclePredictor:
    """Known dynamics: is told the gate model and its true state (the env sets :attr:`model`
    for each episode) and integrates it with the simulator's integrator. Pendulums read their
    state off the true pose (:meth:`~hympc_env.gate_models.GateModel.oracle_state`)."""

    knows_truth = True

    def __init__(self, model: GateModel, dt: float, substeps: int) -> None:
        self.model = model
        self.dt = dt
        self.substeps = substeps
        self._current: np.ndarray | None = None
        self._state: np.ndarray | None = None

    def reset(self, gate_state: np.ndarray, model_state: np.ndarray | None = None) -> None:
        self.observe(gate_state, model_state)

    def observe(self, gate_state: np.ndarray, model_state: np.ndarray | None = None) -> None:
        if model_state is None:
            model_state = self.model.state_from_pose(gate_state)
            if model_state is None:
                raise ValueError(f"the oracle of a {self.model.name!r} gate needs the gate's model state")
        self._current = np.array(gate_state, dtype=np.float64)
        self._state = np.array(model_state, dtype=np.float64)

    def predict(self, n_steps: int) -> np.ndarray:
        assert self._current is not None, "call reset() first"
        state = self.model.oracle_state(self._state, self._current)
        out = self.model.rollout(state, self.dt, n_steps, self.substeps)
        out[0] = self._current
        return out


class _RunningNormalizer:
    """Running mean and standard deviation (Welford), with a floor on the std."""

    def __init__(self, size: int, std_floor: float) -> None:
        self.count = 0
        self.mean = np.zeros(size)
        self.m2 = np.zeros(size)
        self.std_floor = std_floor

    def update(self, value: np.ndarray) -> None:
        self.update_rows(np.asarray(value, dtype=np.float64).reshape(1, -1))

    def update_rows(self, rows: np.ndarray) -> None:
        """Welford's update by each row of ``rows`` (Q, size) in turn (compiled)."""
        self.count = int(welford_rows(self.count, self.mean, self.m2, np.ascontiguousarray(rows)))

    @property
    def std(self) -> np.ndarray:
        var = self.m2 / max(self.count - 1, 1)
        return np.maximum(np.sqrt(var), self.std_floor)

    def state(self) -> dict:
        return {"count": self.count, "mean": self.mean.copy(), "m2": self.m2.copy()}

    def load(self, state: dict) -> None:
        self.count = int(state["count"])
        self.mean = _array(state["mean"]).copy()
        self.m2 = _array(state["m2"]).copy()


class _ReplayMemory:
    """The newest ``capacity`` transitions (inputs (20,), targets (10,)) in arrival order,
    held in two arrays (row ``i`` of :meth:`inputs` is the i-th oldest kept)."""

    def __init__(self, capacity: int) -> None:
        self.capacity = int(capacity)
        self._in = np.empty((2 * self.capacity + 64, 20))
        self._out = np.empty((2 * self.capacity + 64, 10))
        self._start = 0
        self._len = 0

    def __len__(self) -> int:
        return self._len

    def extend(self, inputs: np.ndarray, targets: np.ndarray) -> None:
        """Append Q transitions (oldest first), dropping the oldest beyond the capacity."""
        q = inputs.shape[0]
        if q > self.capacity:
            inputs, targets, q = inputs[-self.capacity :], targets[-self.capacity :], self.capacity
        end = self._start + self._len
        if end + q > self._in.shape[0]:  # compact: keep what stays, at the front
            keep = min(self._len, self.capacity - q)
            self._in[:keep] = self._in[end - keep : end]
            self._out[:keep] = self._out[end - keep : end]
            self._start, self._len, end = 0, keep, keep
        self._in[end : end + q] = inputs
        self._out[end : end + q] = targets
        self._len += q
        if self._len > self.capacity:
            self._start += self._len - self.capacity
            self._len = self.capacity

    def rows(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inputs and targets of the transitions ``idx`` (positions, oldest = 0)."""
        idx = np.asarray(idx) + self._start
        return self._in[idx], self._out[idx]

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies (n, 20) and (n, 10) of everything kept, oldest first."""
        sl = slice(self._start, self._start + self._len)
        return self._in[sl].copy(), self._out[sl].copy()

    def load(self, inputs: np.ndarray, targets: np.ndarray) -> None:
        self._start = self._len = 0
        if len(inputs):
            self.extend(np.asarray(inputs, dtype=np.float64), np.asarray(targets, dtype=np.float64))

    def __getstate__(self) -> dict:
        """Only the kept transitions: the arrays are allocated for ``2 capacity + 64`` rows
        (9.6 MB per predictor at the default capacity), however few are kept, and an SB3 resume
        point pickles one predictor per gate. Where the rows sit in the arrays is not part of
        the state (every read is relative to ``_start``)."""
        kept_in, kept_out = self.arrays()
        return {"capacity": self.capacity, "inputs": kept_in, "targets": kept_out}

    def __setstate__(self, state: dict) -> None:
        if "inputs" not in state:  # pickled before __getstate__: the arrays as they were
            self.__dict__.update(state)
            return
        self.__init__(state["capacity"])
        n = len(state["inputs"])
        self._in[:n], self._out[:n], self._len = state["inputs"], state["targets"], n


_ZERO32 = np.float32(0.0)
_ONE32 = np.float32(1.0)


def _rollout32(previous, current, out, n_steps, ctx) -> None:
    """Rows ``out[:, 1:]`` of a float32 roll-out (see :meth:`MLPPredictor.predict_batch`)."""
    weights, scale, shift, out_std, out_mean = ctx
    n = current.shape[0]
    last = len(weights) - 1
    hidden = [np.empty((n, w.shape[1]), dtype=np.float32) for w, _ in weights[:last]]
    negative = [np.empty_like(h) for h in hidden]
    x = np.empty((n, 20), dtype=np.float32)
    for k in range(n_steps):
        x[:, :10], x[:, 10:] = previous, current
        x *= scale
        x += shift
        h = x
        for i, (wt, b) in enumerate(weights[:last]):
            z, neg = hidden[i], negative[i]
            np.matmul(h, wt, out=z)
            z += b
            np.minimum(z, _ZERO32, out=neg)
            np.exp(neg, out=neg)
            neg -= _ONE32
            np.maximum(z, _ZERO32, out=z)
            z += neg
            h = z
        increment = h @ weights[last][0] + weights[last][1]
        nxt = current + (increment * out_std + out_mean)
        _normalize_quat(nxt)
        out[:, k + 1] = nxt
        previous, current = current, nxt


class MLPPredictor:
    """Online-learned gate model ``f_w(x_{t-d}, x_t) -> x_{t+d}`` (SPEC section 5).

    Args:
        dt: time between observations (s).
        hidden: width of the two hidden ELU layers.
        lr: Adam learning rate.
        updates_per_step: gradient steps per observed state.
        replay: past transitions mixed into each gradient step with the newest one.
        seed: seeds the network initialisation and replay sampling (deterministic).
        memory: size of the replay memory (transitions).
        rollout: ``"exact"`` (float64) or ``"float32"`` (the roll-out's products and ELU in
            single precision, :meth:`predict_batch`); learning is float64 either way.
    """

    knows_truth = False

    @in_own_grad_mode
    def __init__(
        self,
        dt: float,
        hidden: int = 256,
        lr: float = 1e-3,
        updates_per_step: int = 1,
        replay: int = 32,
        seed: int = 0,
        memory: int = 20000,
        rollout: str = "exact",
    ) -> None:
        import torch

        if rollout not in ("exact", "float32"):
            raise ValueError(f"rollout must be 'exact' or 'float32', got {rollout!r}")
        self.rollout = rollout
        self.dt = dt
        self.updates_per_step = updates_per_step
        self.replay = replay
        self.memory = memory
        generator = torch.Generator().manual_seed(seed)
        self.net = torch.nn.Sequential(
            torch.nn.Linear(20, hidden),
            torch.nn.ELU(),
            torch.nn.Linear(hidden, hidden),
            torch.nn.ELU(),
            torch.nn.Linear(hidden, 10),
        ).double()
        with torch.no_grad():
            for layer in self.net:
                if isinstance(layer, torch.nn.Linear):
                    bound = 1.0 / np.sqrt(layer.in_features)
                    layer.weight.uniform_(-bound, bound, generator=generator)
                    layer.bias.uniform_(-bound, bound, generator=generator)
                    if layer.out_features == 10:
                        layer.weight.mul_(0.1)
                        layer.bias.zero_()
        self.optimizer = torch.optim.Adam(self.net.parameters(), lr=lr)
        self.rng = np.random.default_rng(seed)
        self.in_norm = _RunningNormalizer(20, std_floor=1e-3)
        self.out_norm = _RunningNormalizer(10, std_floor=1e-4)
        self._memory = _ReplayMemory(memory)
        self._previous: np.ndarray | None = None
        self._current: np.ndarray | None = None
        self.updates = 0
        self._sync_numpy()

    @in_own_grad_mode
    def __deepcopy__(self, memo: dict) -> MLPPredictor:
        """A deep copy whose tensors are ordinary ones even when copied under
        ``torch.inference_mode()`` (an inference-mode copy could not learn)."""
        new = object.__new__(type(self))
        memo[id(self)] = new
        for key, value in self.__dict__.items():
            setattr(new, key, copy.deepcopy(value, memo))
        return new

    @classmethod
    def from_config(cls, cfg, index: int = 0) -> MLPPredictor:
        """The predictor of gate ``index`` that an env with :class:`~hympc_env.EnvConfig`
        ``cfg`` builds (``predictor_*`` fields; seed ``predictor_seed + index``), untrained."""
        return cls(
            cfg.dt_s,
            hidden=cfg.predictor_hidden,
            lr=cfg.predictor_lr,
            updates_per_step=cfg.predictor_updates_per_step,
            replay=cfg.predictor_replay,
            seed=cfg.predictor_seed + index,
            rollout=cfg.predictor_rollout,
        )

    # --- episode interface ----------------------------------------------------------------------
    def reset(self, gate_state: np.ndarray, model_state: np.ndarray | None = None) -> None:
        self._previous = None
        self._current = np.array(gate_state, dtype=np.float64)

    def observe(self, gate_state: np.ndarray, model_state: np.ndarray | None = None) -> None:
        new = np.array(gate_state, dtype=np.float64)
        if self._previous is not None and self._current is not None:
            self._learn(np.concatenate([self._previous, self._current]), new - self._current)
        self._previous, self._current = self._current, new

    def predict(self, n_steps: int) -> np.ndarray:
        assert self._current is not None, "call reset() first"
        if self.rollout == "float32":
            previous = self._previous if self._previous is not None else self._current
            return self.predict_batch(previous[None], self._current[None], n_steps)[0]
        out = np.empty((n_steps + 1, 10))
        out[0] = self._current
        previous = self._previous if self._previous is not None else self._current
        current = self._current
        for k in range(n_steps):
            nxt = current + self._increment(np.concatenate([previous, current]))
            _normalize_quat(nxt)
            out[k + 1] = nxt
            previous, current = current, nxt
        return out

    # --- learning ---------------------------------------------------------------------------------
    def _learn(self, inputs: np.ndarray, target: np.ndarray) -> None:
        self.learn_batch(inputs[None], target[None])

    @property
    def _torch(self) -> Any:
        """The torch module (imported on first use of the mlp; not an attribute, so that the
        predictor pickles and deep-copies)."""
        import torch

        return torch

    @in_own_grad_mode
    def learn_batch(self, inputs: np.ndarray, targets: np.ndarray) -> None:
        """Learn Q new transitions at once (inputs (Q, 20), targets (Q, 10), in order): each
        of the ``updates_per_step`` gradient steps uses the Q newest plus ``replay`` drawn
        from the memory. Q = 1 is one observed state of one env; a vector env's shared
        predictor passes its envs' newest transitions together."""
        torch = self._torch
        q = inputs.shape[0]
        if q == 0:
            return
        inputs = np.ascontiguousarray(inputs, dtype=np.float64)
        targets = np.ascontiguousarray(targets, dtype=np.float64)
        self.in_norm.update_rows(inputs)
        self.out_norm.update_rows(targets)
        self._memory.extend(inputs, targets)
        n = len(self._memory)
        q = min(q, n)
        for _ in range(self.updates_per_step):
            extra = self.rng.integers(0, n, size=min(self.replay, n - q)) if n > q else []
            idx = np.concatenate([np.arange(n - q, n), np.asarray(extra, dtype=int)]).astype(int)
            rows_in, rows_out = self._memory.rows(idx)
            x = (rows_in - self.in_norm.mean) / self.in_norm.std
            y = (rows_out - self.out_norm.mean) / self.out_norm.std
            loss = torch.mean((self.net(torch.from_numpy(x)) - torch.from_numpy(y)) ** 2)
            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()
            self.updates += 1
        self._sync_numpy()

    def _sync_numpy(self) -> None:
        """Copy the weights and normalisers for the fast numpy roll-out."""
        layers = [m for m in self.net if isinstance(m, self._torch.nn.Linear)]
        self._weights = [(m.weight.detach().numpy().copy(), m.bias.detach().numpy().copy()) for m in layers]
        if self.rollout == "float32":
            self._weights32 = [(w.T.astype(np.float32), b.astype(np.float32)) for w, b in self._weights]
        self._in_mean, self._in_std = self.in_norm.mean.copy(), self.in_norm.std
        self._out_mean, self._out_std = self.out_norm.mean.copy(), self.out_norm.std

    def _increment(self, inputs: np.ndarray) -> np.ndarray:
        h = (inputs - self._in_mean) / self._in_std
        last = len(self._weights) - 1
        for i, (w, b) in enumerate(self._weights):
            if i < last:
                h = w @ h
                bias_elu(h[None], b)  # h + b, then ELU (compiled, the same floats)
            else:
                h = w @ h + b
        return h * self._out_std + self._out_mean

    def predict_batch(
        self, previous: np.ndarray, current: np.ndarray, n_steps: int, threads: int | None = 1
    ) -> np.ndarray:
        """Roll-outs (N, n_steps + 1, 10) of N gates from their previous and current states
        (N, 10) each, one matrix product per layer and step for all N (numpy's BLAS).

        ``rollout="exact"``: float64, the hidden layers' bias and ELU compiled
        (:func:`~hympc_env.mlp_kernels.bias_elu`, on up to ``threads`` numba threads, None: all;
        the floats do not depend on it). ``"float32"``: the network in single precision with
        ``ELU(z) = max(z, 0) + exp(min(z, 0)) - 1`` (numpy's vectorised exp), the states
        and their recursion in float64."""
        if self.rollout == "float32":
            return self._predict_batch32(previous, current, n_steps)
        n = current.shape[0]
        out = np.empty((n, n_steps + 1, 10))
        out[:, 0] = current
        last = len(self._weights) - 1
        hidden = [np.empty((n, w.shape[0])) for w, _ in self._weights[:last]]
        transposed = [w.T for w, _ in self._weights]
        for k in range(n_steps):
            h = (np.concatenate([previous, current], axis=1) - self._in_mean) / self._in_std
            for i, (_, b) in enumerate(self._weights[:last]):
                np.matmul(h, transposed[i], out=hidden[i])
                h = bias_elu(hidden[i], b, threads)
            h = h @ transposed[last] + self._weights[last][1]
            nxt = current + (h * self._out_std + self._out_mean)
            _normalize_quat(nxt)
            out[:, k + 1] = nxt
            previous, current = current, nxt
        return out

    def _predict_batch32(self, previous: np.ndarray, current: np.ndarray, n_steps: int) -> np.ndarray:
        out = np.empty((current.shape[0], n_steps + 1, 10))
        out[:, 0] = current
        scale = (1.0 / self._in_std).astype(np.float32)
        shift = (-self._in_mean / self._in_std).astype(np.float32)
        _rollout32(
            previous, current, out, n_steps, (self._weights32, scale, shift, self._out_std, self._out_mean)
        )
        return out

    # --- persistence --------------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "net": self.net.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "in_norm": self.in_norm.state(),
            "out_norm": self.out_norm.state(),
            **dict(zip(("inputs", "targets"), self._memory_arrays(), strict=True)),
            "rng": self.rng.bit_generator.state,
            "updates": self.updates,
            "dt": self.dt,
        }

    def _memory_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The replay memory as saved: (n, 20) and (n, 10) arrays (an empty memory as (0,),
        the format of files written before the memory was held in arrays)."""
        if not len(self._memory):
            return np.asarray([]), np.asarray([])
        return self._memory.arrays()

    @in_own_grad_mode
    def load_state_dict(self, state: dict) -> None:
        if abs(float(state["dt"]) - self.dt) > 1e-12:
            raise ValueError(f"predictor was trained with dt={state['dt']}, env uses dt={self.dt}")
        self.net.load_state_dict(state["net"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.in_norm.load(state["in_norm"])
        self.out_norm.load(state["out_norm"])
        self._memory.load(_array(state["inputs"]).reshape(-1, 20), _array(state["targets"]).reshape(-1, 10))
        self.rng.bit_generator.state = state["rng"]
        self.updates = int(state["updates"])
        self._sync_numpy()

    def save(self, path: str | Path) -> None:
        """Write weights, normalisers, optimiser and replay memory to ``path`` (file format
        :data:`PREDICTOR_FORMAT`: only tensors, numbers, strings and containers, so that
        :func:`read_predictor_file` reads it without running any code)."""
        self._torch.save(_to_file_format(self.state_dict()), str(path))

    def load(self, path: str | Path) -> None:
        """Load what :meth:`save` wrote; a missing file raises ``FileNotFoundError``."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"gate predictor checkpoint not found: {path}")
        self.load_state_dict(read_predictor_file(path))


class SharedMLP:
    """One :class:`MLPPredictor` learned by the N envs of a vector env at once (they share the
    gate's physics): each env watches its gate through its own :attr:`views` entry, the
    transitions the envs observe in a control step are queued, and :meth:`flush` learns them
    in one :meth:`MLPPredictor.learn_batch` (the N newest plus ``replay`` from the pooled
    memory per gradient step). :meth:`predict` rolls the network out for many envs at once.

    What that means: the network sees N times as many transitions per control step as a
    single env's, with N times fewer gradient steps per transition; its memory pools every
    env's gates. Its weights and replay draws depend on the predictor seed, on N and on the
    order of the envs, so a vector env of N reproduces itself, not N single envs.
    """

    def __init__(self, predictor: MLPPredictor, n_envs: int, threads: int | None | str = "auto") -> None:
        self.predictor = predictor
        self.threads = threads
        """numba threads of the roll-out's compiled ELU (None: all; results do not depend on
        it). ``"auto"`` (default) measures one thread against all of them as the envs fly
        and uses the faster (:class:`~hympc_env.thread_choice.ThreadChoice`): a roll-out of
        50 steps is a hundred short parallel regions, faster on two threads of an idle
        machine, twice as slow when another process holds a core."""
        self._choice = ThreadChoice((1, None)) if threads == "auto" else ThreadChoice((threads,))
        self._inputs: list[np.ndarray] = []
        self._targets: list[np.ndarray] = []
        self.views = [SharedMLPView(self) for _ in range(n_envs)]

    def queue(self, inputs: np.ndarray, target: np.ndarray) -> None:
        self._inputs.append(inputs)
        self._targets.append(target)

    def flush(self) -> None:
        """Learn the queued transitions (one batched step); a no-op when none are queued."""
        if self._inputs:
            inputs, targets = np.stack(self._inputs), np.stack(self._targets)
            self._inputs, self._targets = [], []
            self.predictor.learn_batch(inputs, targets)

    def predict(self, views: list[SharedMLPView], n_steps: int) -> np.ndarray:
        """Predicted states (len(views), n_steps + 1, 10) of the views' gates."""
        self.flush()
        current = np.stack([v.current for v in views])
        previous = np.stack([v.current if v.previous is None else v.previous for v in views])
        with self._choice.timed(len(views) * n_steps) as threads:
            return self.predictor.predict_batch(previous, current, n_steps, threads)


class SharedMLPView:
    """One env's :class:`GatePredictor` over a :class:`SharedMLP`."""

    knows_truth = False

    def __init__(self, shared: SharedMLP) -> None:
        self.shared = shared
        self.previous: np.ndarray | None = None
        self.current: np.ndarray | None = None

    def reset(self, gate_state: np.ndarray, model_state: np.ndarray | None = None) -> None:
        self.previous, self.current = None, np.array(gate_state, dtype=np.float64)

    def observe(self, gate_state: np.ndarray, model_state: np.ndarray | None = None) -> None:
        new = np.array(gate_state, dtype=np.float64)
        if self.previous is not None and self.current is not None:
            self.shared.queue(np.concatenate([self.previous, self.current]), new - self.current)
        self.previous, self.current = self.current, new

    def predict(self, n_steps: int) -> np.ndarray:
        assert self.current is not None, "call reset() first"
        return self.shared.predict([self], n_steps)[0]


PREDICTOR_FORMAT = 2
"""Version of the gate predictor file (``MLPPredictor.save``). 1 (before issue 26): numpy
arrays for the normalisers and the replay memory; 2: every array a float64 tensor, and a
``"format"`` entry. Both are read with ``torch.load(weights_only=True)``, which runs no code;
version 1's numpy arrays are let through by an allow-list of numpy's array reconstruction."""


def _array(value) -> np.ndarray:
    """A float64 numpy array of a tensor or an array (the two file formats)."""
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    return np.asarray(value, dtype=np.float64)


def _to_file_format(state: dict) -> dict:
    """:meth:`MLPPredictor.state_dict` with its numpy arrays as tensors (format 2)."""
    import torch

    def tensor(a) -> torch.Tensor:
        return torch.tensor(np.asarray(a, dtype=np.float64))

    out = dict(state)
    for key in ("in_norm", "out_norm"):
        out[key] = {**state[key], "mean": tensor(state[key]["mean"]), "m2": tensor(state[key]["m2"])}
    out["inputs"], out["targets"] = tensor(state["inputs"]), tensor(state["targets"])
    out["format"] = PREDICTOR_FORMAT
    return out


def _numpy_array_globals() -> list:
    """What unpickling a numeric numpy array needs (format 1 files), under the names numpy 1
    and 2 write: array reconstruction and dtypes, nothing that can run code."""
    try:
        from numpy._core import multiarray
    except ImportError:  # numpy < 2
        from numpy.core import multiarray
    allowed = [
        multiarray._reconstruct,
        (multiarray._reconstruct, "numpy.core.multiarray._reconstruct"),
        (multiarray._reconstruct, "numpy._core.multiarray._reconstruct"),
        np.ndarray,
        np.dtype,
    ]
    allowed += [type(np.dtype(t)) for t in (np.float64, np.float32, np.int64, np.bool_)]
    return allowed


def _load_failure(exc: Exception) -> str:
    """One line on why ``torch.load(weights_only=True)`` refused or failed (torch's own text
    suggests loading the file unsafely; this names what the file holds instead)."""
    text = str(exc)
    if "Weights only load failed" in text:
        import re

        found = re.search(r"(?:[Uu]nsupported global:? GLOBAL|unsupported GLOBAL) ([\w.]+)", text)
        what = f" (it holds {found.group(1)})" if found else ""
        return f"refused: it is not plain data{what}; hympc never runs code from a predictor file"
    return first_line(exc)


def read_predictor_file(path: str | Path) -> dict:
    """The state dict that :meth:`MLPPredictor.save` wrote to ``path``, read without running
    any code it may contain (``torch.load(weights_only=True)``); a missing file raises
    ``FileNotFoundError``, anything else that is not one ``ValueError`` (one line, naming it)."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"gate predictor checkpoint not found: {path}")
    try:
        with torch.serialization.safe_globals(_numpy_array_globals()):
            state = torch.load(str(path), weights_only=True, map_location="cpu")
    except Exception as exc:  # corrupt, not a torch file, or something that is not plain data
        raise ValueError(
            f"{path} is not a readable gate predictor checkpoint ({_load_failure(exc)})"
        ) from None
    missing = [
        k
        for k in ("net", "optimizer", "in_norm", "out_norm", "dt")
        if not isinstance(state, dict) or k not in state
    ]
    if missing:
        raise ValueError(f"{path} is not a hympc gate predictor checkpoint (missing {missing})")
    version = state.get("format", 1)
    if version not in (1, PREDICTOR_FORMAT):
        raise ValueError(f"{path}: gate predictor file format {version!r}; this hympc reads 1 and 2")
    return state


def check_predictor_file(path: str | Path) -> None:
    """Raise as :func:`read_predictor_file` unless ``path`` (or, for several gates, its first
    ``.g0`` file) is a readable gate predictor checkpoint."""
    path = Path(path)
    if not path.is_file() and Path(predictor_file(path, 0, 2)).is_file():
        path = Path(predictor_file(path, 0, 2))
    read_predictor_file(path)


def predictor_file(path: str | Path, index: int, n_gates: int) -> str:
    """The file of gate ``index``'s predictor: ``path`` itself for one gate, else
    ``name.g<index>.pt`` next to it (what ``save_predictor`` writes)."""
    if n_gates == 1:
        return str(path)
    stem, dot, ext = str(path).rpartition(".")
    return f"{stem}.g{index}.{ext}" if dot else f"{path}.g{index}"


# --- the registry's factories (:data:`hympc_env.registry.PREDICTORS`) -----------------------------
def make_mlp(cfg: Any, model: GateModel, index: int) -> MLPPredictor:
    """Gate ``index``'s untrained mlp predictor (:meth:`MLPPredictor.from_config`; the env
    loads ``predictor_path`` into it). It is not told the gate: ``model`` is unused."""
    return MLPPredictor.from_config(cfg, index)


def make_oracle(cfg: Any, model: GateModel, index: int) -> OraclePredictor:
    """The oracle of the gate with true model ``model``."""
    return OraclePredictor(model, cfg.dt_s, cfg.sim_substeps)


def make_constant_velocity(cfg: Any, model: GateModel, index: int) -> ConstantVelocityPredictor:
    """A constant-velocity predictor (not told the gate)."""
    return ConstantVelocityPredictor(cfg.dt_s)
