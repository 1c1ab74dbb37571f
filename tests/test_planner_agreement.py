"""The fast planner (iLQR with warm starts) against the CasADi reference on closed-loop states.

On 12 states of seeded flights (random decisions, oracle predictor), both plan the same
candidates (3 lambdas x 11 passing times); per state we compare the chosen ``(lambda, t_p)``
(argmax of R(Gamma)), the first control of the reference's choice, and its R(Gamma).
Issue 5's criteria: the choice within one grid step in >= 95 % of states, the first control
within 2 % of each input's range (with 12 states, 95 % means every state). The project's
one iLQR-vs-CasADi agreement test (``benchmarks/mpc_solve.py`` measures more states). The
fast planner is checked with the default 2 warm-start chains and with ``mpc_plan_chains=8``
(the chains laid out over problems, 4 per vector instruction), against the same reference.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hympc_env  # noqa: F401

LAMBDAS = np.array([0.0, 0.3, 0.7])
GRID_S = 0.1
N_STATES = 12


def closed_loop_states(n: int):
    """Yield the fast env at ``n`` states of seeded flights with random decisions."""
    env = gym.make("SwingingGate-v0", predictor="oracle")
    core = env.unwrapped
    rng = np.random.default_rng(7)
    found, seed = 0, 0
    while found < n:
        env.reset(seed=seed)
        seed += 1
        done = False
        while not done and found < n:
            if core.steps % 3 == 1:
                found += 1
                yield core
            action = rng.uniform(-1, 1, size=2).astype(np.float32)
            _, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
    env.close()


CHAINS = (2, 8)


@pytest.fixture(scope="module")
def comparison():
    reference = gym.make("SwingingGate-v0", predictor="oracle", mpc_solver="fatrop").unwrapped
    reference.reset(seed=0)
    more_chains = gym.make("SwingingGate-v0", predictor="oracle", mpc_plan_chains=CHAINS[1]).unwrapped
    more_chains.reset(seed=0)
    lam, t_p = np.meshgrid(LAMBDAS, np.arange(0.0, 1.0 + 1e-9, GRID_S), indexing="ij")
    lam, t_p = lam.ravel(), t_p.ravel()
    rows: dict[int, list] = {c: [] for c in CHAINS}
    for core in closed_loop_states(N_STATES):
        assert core.cfg.mpc_plan_chains == CHAINS[0]
        more_chains.copy_flight_state(core)
        fast_plans = {CHAINS[0]: core.plan(lam, t_p), CHAINS[1]: more_chains.plan(lam, t_p)}
        reference.copy_flight_state(core)
        ref = reference.plan(lam, t_p)
        i_ref = ref.best()
        for chains, fast in fast_plans.items():
            i_fast = fast.best()
            rows[chains].append(
                {
                    "same_choice": bool(
                        lam[i_fast] == lam[i_ref] and abs(t_p[i_fast] - t_p[i_ref]) <= GRID_S + 1e-9
                    ),
                    "u_fast": fast.inputs[i_ref, 0],
                    "u_ref": ref.inputs[i_ref, 0],
                    "r_fast": float(fast.reward[i_ref]),
                    "r_ref": float(ref.reward[i_ref]),
                    "ok": bool(fast.ok[i_ref] and ref.ok[i_ref]),
                }
            )
    return rows, reference.cfg


@pytest.mark.parametrize("chains", CHAINS)
def test_chosen_decision_agrees_in_95_percent_of_states(comparison, chains):
    rows, _ = comparison[0][chains], comparison[1]
    assert len(rows) == N_STATES
    agree = np.mean([r["same_choice"] for r in rows])
    assert agree >= 0.95, f"choice agrees in {100 * agree:.0f} % of states"


@pytest.mark.parametrize("chains", CHAINS)
def test_first_control_within_two_percent_of_its_range(comparison, chains):
    rows, cfg = comparison[0][chains], comparison[1]
    span = np.array([cfg.thrust_max_mps2 - cfg.thrust_min_mps2] + [2 * cfg.body_rate_max_radps] * 3)
    assert all(r["ok"] for r in rows)
    worst = np.array([np.abs(r["u_fast"] - r["u_ref"]) / span for r in rows])
    within = np.mean(np.all(worst <= 0.02, axis=1))
    assert within >= 0.95, (
        f"first control within 2 % in {100 * within:.0f} % of states (worst {worst.max():.3f})"
    )


@pytest.mark.parametrize("chains", CHAINS)
def test_reward_of_the_choice_agrees(comparison, chains):
    rows, _ = comparison[0][chains], comparison[1]
    close = [abs(r["r_fast"] - r["r_ref"]) <= 0.05 * abs(r["r_ref"]) + 0.05 for r in rows]
    assert np.mean(close) >= 0.95
