"""The native vector env under random calls (issue 26): a Hypothesis state machine over
seeded, unseeded and optioned resets, in-range, extreme, out-of-range and t_p = 0 actions,
refused NaN actions and autoresets, for every id with the oracle predictor and one with the mlp;
the checks are :class:`hympc_env.fuzz.VectorChecker`'s (``python -m hympc_env.fuzz`` runs them
for longer). A failed MPC solve in one env leaves the others' steps bit for bit unchanged."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, precondition, rule

from hympc_env.fuzz import VectorChecker, all_ids
from hympc_env.mpc_problem import MPCSolution

N = 3
ACTION = st.floats(-1.0, 1.0, width=32)
EXTREME = st.sampled_from([-1.0, 1.0, -1e6, 1e6, -1.5, 1.5, np.finfo(np.float32).max])


def _machine(env_id: str, kwargs: dict, runs: list):
    """The state machine; each run appends ``(calls, problems)`` of its checker to ``runs``."""

    class VectorEnvMachine(RuleBasedStateMachine):
        def __init__(self) -> None:
            super().__init__()
            self.checker = VectorChecker(env_id, N, kwargs, strict=True)

        @initialize(seed=st.integers(0, 2**31 - 1))
        def start(self, seed):
            self.checker.reset(seed=seed)

        @rule(
            seed=st.one_of(st.none(), st.integers(0, 2**31 - 1)),
            distance=st.one_of(st.none(), st.floats(1, 6)),
        )
        def reset(self, seed, distance):
            self.checker.reset(
                seed=seed, options=None if distance is None else {"axial_distance_m": distance}
            )

        @rule(values=st.lists(st.one_of(ACTION, EXTREME), min_size=2 * N, max_size=2 * N))
        def step(self, values):
            self.checker.step(np.array(values, dtype=np.float32).reshape(N, 2))

        @rule(lam=ACTION)
        def step_passing_now(self, lam):
            actions = np.full((N, 2), -1.0, dtype=np.float32)  # t_p = 0
            actions[:, 0] = lam
            self.checker.step(actions)

        @rule(index=st.integers(0, N - 1))
        def nan_is_refused(self, index):
            self.checker.step_nan(index)

        @precondition(lambda self: self.checker.log is not None and len(self.checker.log) <= 8)
        @rule()
        def replay_is_identical(self):
            self.checker.replay()

        @invariant()
        def no_problems(self):
            assert not self.checker.problems

        def teardown(self):
            runs.append((self.checker.calls, list(self.checker.problems)))
            self.checker.close()

    return VectorEnvMachine


CASES = [(env_id, {"predictor": "oracle"}) for env_id in all_ids()] + [
    (
        "SwingingGateAgile-v1",
        {"predictor": "mlp", "predictor_hidden": 16, "predictor_replay": 2, "predictor_path": None},
    )
]


@pytest.mark.parametrize(("env_id", "kwargs"), CASES, ids=[f"{c[0]}-{c[1]['predictor']}" for c in CASES])
def test_vector_env_state_machine(env_id, kwargs):
    runs: list = []
    machine = _machine(env_id, kwargs, runs)
    machine.TestCase.settings = settings(
        max_examples=3,
        stateful_step_count=10,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow],
    )
    machine.TestCase().runTest()
    assert len(runs) >= 1 and sum(calls for calls, _ in runs) > len(runs)  # the machines did step
    assert [problems for _, problems in runs if problems] == []


@pytest.mark.parametrize("predictor", ["oracle", "mlp"])
def test_a_failed_solve_in_one_env_leaves_the_others_unchanged(predictor):
    """Env 1's MPC fails at step 3 (non-finite solution): it applies the shifted plan, counts
    the failure, and envs 0 and 2 fly exactly as without the fault."""
    kwargs = {"predictor": predictor, "predictor_hidden": 16, "predictor_replay": 2}
    clean = gym.make_vec("SwingingGate-v0", num_envs=N, **kwargs)
    faulty = gym.make_vec("SwingingGate-v0", num_envs=N, **kwargs)
    inner = faulty.mpc._solve_problems
    calls = {"n": 0}

    def failing(batch, guesses, pools):
        calls["n"] += 1
        out = inner(batch, guesses, pools)
        if calls["n"] == 3:
            row = int(np.flatnonzero(batch.slots == 1)[0])
            s = out[row]
            out[row] = MPCSolution(s.states * np.nan, s.inputs * np.nan, False, "injected failure", 0.0, 0)
        return out

    faulty.mpc._solve_problems = failing
    rng = np.random.default_rng(0)
    a, _ = clean.reset(seed=5)
    b, _ = faulty.reset(seed=5)
    for step in range(8):
        actions = rng.uniform(-1, 1, (N, 2)).astype(np.float32)
        a, ra, ta, tra, ia = clean.step(actions)
        b, rb, tb, trb, ib = faulty.step(actions)
        for i in (0, 2):
            assert np.array_equal(a[i], b[i]) and ra[i] == rb[i], f"env {i} changed at step {step}"
        if step == 2:
            assert not ib["mpc_ok"][1] and ib["mpc_ok"][[0, 2]].all()
            assert ib["mpc_failures"][1] == 1 and np.isfinite(b[1]).all()
    assert ia["mpc_failures"][1] == 0
