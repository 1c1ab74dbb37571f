"""Choosing the shipped run on validation seeds (hympc_train/run_selection.py)."""

from hympc_train.run_selection import run_index, select


def _row(level, method, success, episodes=20, env_id="SwingingGateAgile-v1", error=""):
    return {
        "level": str(level),
        "env_id": env_id,
        "method": method,
        "success_rate": str(success),
        "episodes": str(episodes),
        "error_mean_m": str(error),
    }


def test_the_best_validation_run_is_chosen_and_ties_go_to_the_lower_index():
    rows = [
        _row(1, "ppo@0", 0.40),
        _row(1, "ppo@1", 0.65),
        _row(1, "ppo@2", 0.65),
        _row(1, "random", 0.9),  # a fixed method: never a candidate
        _row(2, "hympc-nn@0", 0.2, env_id="SwingingGateUnknown-v1"),
        _row(2, "hympc-nn@1", 0.1, env_id="SwingingGateUnknown-v1"),
        _row(1, "ppo@10", 0.5),
    ]
    chosen = select(rows)
    assert [(c["level"], c["method"], c["key"]) for c in chosen] == [
        (1, "ppo", "ppo@1"),
        (2, "hympc-nn", "hympc-nn@0"),
    ]
    assert chosen[0]["candidates"] == {"ppo@0": 0.4, "ppo@1": 0.65, "ppo@2": 0.65, "ppo@10": 0.5}
    assert chosen[1]["env_id"] == "SwingingGateUnknown-v1" and chosen[0]["episodes"] == 20


def test_a_tie_goes_to_the_lower_error_then_to_the_lower_index():
    rows = [
        _row(1, "ppo@0", 0.65, error=0.31),
        _row(1, "ppo@1", 0.65, error=0.22),
        _row(1, "ppo@2", 0.65, error=0.22),
        _row(1, "ppo@3", 0.40, error=0.05),  # less success: never chosen for its error
        _row(2, "sac@0", 0.0, env_id="SwingingGateUnknown-v1"),  # no gate crossed: no error
        _row(2, "sac@1", 0.0, env_id="SwingingGateUnknown-v1", error=0.9),
    ]
    assert [c["key"] for c in select(rows)] == ["ppo@1", "sac@1"]


def test_run_index():
    assert run_index("ppo@12") == 12 and run_index("ppo") == 0
