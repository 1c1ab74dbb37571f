"""Algorithm 2 distillation (hympc_train.distill) and the NN policy (hympc_train.nn_policy),
on synthetic data where lambda and t_p are smooth known functions of o_t."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from hympc_env.config import ConfigError
from hympc_train.config import DistillConfig, load_config
from hympc_train.dataset import target_spread
from hympc_train.distill import split_indices, train_policy_networks
from hympc_train.nn_policy import NNPolicy, load

T_P = 1.0
FAST = DistillConfig(hidden=32, layers=2, lr=3e-3, batch_size=128, max_epochs=60, patience=60)


def synthetic_data(n_episodes: int = 40, steps: int = 50, seed: int = 0) -> dict[str, np.ndarray]:
    """Episodes of a drone closing on a gate; lam = sigmoid(a.o + c), t_p = 0.5 + 0.3 tanh(b.o) (s)."""
    rng = np.random.default_rng(seed)
    t = np.tile(np.arange(steps) * 0.02, n_episodes)
    episode = np.repeat(np.arange(n_episodes), steps)
    p0 = rng.normal(size=(n_episodes, 3)) * [1.5, 0.5, 0.8] + [6.0, 0.0, 1.0]
    v = rng.normal(size=(n_episodes, 3))
    obs = np.zeros((n_episodes * steps, 20))
    obs[:, 0:3] = p0[episode] - v[episode] * t[:, None]
    obs[:, 3:6] = v[episode] + 0.2 * np.sin(3 * t)[:, None]
    obs[:, 6:10] = 0.05 * rng.normal(size=(len(t), 4))
    obs[:, 10:] = rng.normal(size=(len(t), 10))
    a = np.array([0.5, -0.3, 0.2, 0.4, 0.1, -0.2, 0.3, 0.0, -0.3, 0.1])
    b = np.array([-0.2, 0.3, 0.1, -0.4, 0.2, 0.3, 0.0, 0.2, 0.0, -0.1])
    o = obs[:, :10]
    n = len(t)
    return {
        "obs": obs.astype(np.float32),
        "lam": 1.0 / (1.0 + np.exp(-(o @ a - 2.5))),
        "t_p": 0.5 + 0.3 * np.tanh(o @ b),
        "t": t,
        "episode": episode.astype(np.int64),
        "seed": np.full(n, 7, dtype=np.int64),
        "success": np.ones(n, dtype=bool),
        "traversal_error_m": np.full(n, 0.1),
    }


@pytest.fixture(scope="module")
def data() -> dict[str, np.ndarray]:
    return synthetic_data()


@pytest.fixture(scope="module")
def trained(data, tmp_path_factory):
    out = tmp_path_factory.mktemp("distill")
    return train_policy_networks(data, FAST, seed=0, out_dir=out, prediction_horizon_s=T_P, progress=False)


def read_metrics(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_training_fits_smooth_targets(data, trained):
    var_lam = float(np.var(data["lam"]))
    var_tp = float(np.var(data["t_p"] / T_P))
    assert trained.split == "episode"
    assert trained.n_train + trained.n_val == len(data["lam"])
    assert trained.n_val == 8 * 50  # 20 % of 40 episodes
    assert trained.losses["lambda"]["best_val"] < 0.1 * var_lam
    assert trained.losses["tp"]["best_val"] < 0.1 * var_tp
    rows = read_metrics(trained.metrics_path)
    assert float(rows[-1]["val_loss_lambda"]) < 0.5 * float(rows[0]["val_loss_lambda"])
    assert float(rows[-1]["val_loss_tp"]) < 0.5 * float(rows[0]["val_loss_tp"])
    # the kept weights are those of the best validation epoch
    best = rows[trained.best_epoch_lambda - 1]
    best_val = trained.losses["lambda"]["best_val"]
    assert float(best["val_loss_lambda"]) == pytest.approx(best_val)
    assert min(float(r["val_loss_lambda"]) for r in rows) == pytest.approx(best_val)
    assert float(rows[-1]["val_loss_tp"]) == pytest.approx(trained.losses["tp"]["final_val"])
    # the result's losses are the checkpoint's, and the result is JSON-friendly
    assert load(trained.checkpoint_path).metadata["losses"] == trained.losses
    summary = json.loads(json.dumps(trained.to_dict()))
    assert summary["checkpoint_path"] == str(trained.checkpoint_path)
    assert summary["losses"] == trained.losses
    assert summary["targets"] == target_spread(data, T_P)


def test_target_spread_by_hand():
    data = {
        "lam": np.array([0.0, 1.0, 0.0, 0.5, 0.5]),
        "t_p": np.array([0.0, 1.0, 0.0, 1.0, 1.0]),
        "episode": np.array([3, 3, 3, 4, 4]),
    }
    spread = target_spread(data, prediction_horizon_s=2.0)
    # steps within an episode: 1, -1 (episode 3) and 0 (episode 4); 0 -> 0.5 crosses episodes
    assert spread["lambda"]["step_noise"] == pytest.approx(0.5 * 2 / 3)
    assert spread["lambda"]["variance"] == pytest.approx(0.14)
    assert spread["tp"]["step_noise"] == pytest.approx(0.5 * 0.5 / 3)  # t_p / 2
    assert spread["tp"]["variance"] == pytest.approx(np.var([0, 0.5, 0, 0.5, 0.5]))
    lonely = target_spread({**data, "episode": np.arange(5)}, 2.0)
    assert np.isnan(lonely["lambda"]["step_noise"])


def test_target_spread_sees_noise_added_to_smooth_targets(data):
    smooth = target_spread(data, T_P)
    for key in ("lambda", "tp"):
        assert smooth[key]["step_noise"] < 0.01 * smooth[key]["variance"]
    noise = np.random.default_rng(1).normal(scale=0.1, size=len(data["lam"]))
    noisy = target_spread({**data, "lam": data["lam"] + noise}, T_P)["lambda"]["step_noise"]
    assert noisy == pytest.approx(0.01, rel=0.15)


def test_metrics_csv_and_plot(trained):
    rows = read_metrics(trained.metrics_path)
    assert list(rows[0]) == [
        "epoch",
        "train_loss_lambda",
        "val_loss_lambda",
        "train_loss_tp",
        "val_loss_tp",
        "seconds",
    ]
    assert len(rows) == trained.epochs_run == FAST.max_epochs
    assert [int(r["epoch"]) for r in rows] == list(range(1, trained.epochs_run + 1))
    assert trained.plot_path.is_file() and trained.plot_path.stat().st_size > 1000
    assert trained.plot_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_policy_predicts_in_range_and_single_matches_batch(data, trained):
    policy = load(trained.checkpoint_path)
    assert isinstance(policy, NNPolicy)
    assert policy.prediction_horizon_s == T_P and policy.inputs == "relative"
    assert policy.path == trained.checkpoint_path
    obs = data["obs"][::37]
    lam, t_p = policy.predict_batch(obs)
    assert lam.shape == t_p.shape == (len(obs),)
    single = np.array([policy.predict(o) for o in obs])
    np.testing.assert_allclose(single[:, 0], lam, atol=1e-5)
    np.testing.assert_allclose(single[:, 1], t_p, atol=1e-5)
    # close to the known functions
    assert np.sqrt(np.mean((lam - data["lam"][::37]) ** 2)) < 0.1
    assert np.sqrt(np.mean((t_p - data["t_p"][::37]) ** 2)) < 0.1
    # far outside the data the outputs are still clipped to the ranges
    wild = np.random.default_rng(1).normal(scale=100.0, size=(200, 20))
    lam_w, tp_w = policy.predict_batch(wild)
    assert lam_w.min() >= 0.0 and lam_w.max() <= 1.0
    assert tp_w.min() >= 0.0 and tp_w.max() <= T_P
    for o in wild[:20]:
        lam_1, tp_1 = policy.predict(o)
        assert isinstance(lam_1, float) and 0.0 <= lam_1 <= 1.0 and 0.0 <= tp_1 <= T_P
    # o_t alone (10 entries) is accepted for the relative input
    assert policy.predict(obs[0][:10]) == pytest.approx(policy.predict(obs[0]))
    with pytest.raises(ValueError, match="entries"):
        policy.predict(np.zeros(7))
    with pytest.raises(ValueError, match="NaN"):
        policy.predict(np.full(20, np.nan))


def test_same_seed_same_checkpoint_other_seed_differs(data, tmp_path):
    cfg = DistillConfig(hidden=16, layers=2, batch_size=128, max_epochs=3, patience=3)
    small = {k: v[:600] for k, v in data.items()}
    runs = [
        train_policy_networks(small, cfg, seed=s, out_dir=tmp_path / name, progress=(name == "a"))
        for s, name in ((3, "a"), (3, "b"), (4, "c"))
    ]
    a, b, c = (torch.load(r.checkpoint_path, weights_only=True) for r in runs)
    for net in ("lambda_net", "tp_net"):
        for key in a[net]:
            assert torch.equal(a[net][key], b[net][key])
        assert any(not torch.equal(a[net][k], c[net][k]) for k in a[net])
    assert runs[0].checkpoint_path.read_bytes() == runs[1].checkpoint_path.read_bytes()


def test_early_stopping_stops_before_max_epochs(tmp_path):
    noise = synthetic_data(n_episodes=10, steps=30, seed=2)
    rng = np.random.default_rng(0)
    noise["lam"] = rng.uniform(
        0, 1, len(noise["lam"])
    )  # nothing to learn: validation cannot improve for long
    noise["t_p"] = rng.uniform(0, T_P, len(noise["t_p"]))
    cfg = DistillConfig(hidden=16, lr=1e-2, batch_size=64, max_epochs=200, patience=2)
    result = train_policy_networks(noise, cfg, seed=0, out_dir=tmp_path, progress=False)
    assert result.stopped_early and result.epochs_run < cfg.max_epochs
    assert result.epochs_run == max(result.best_epoch_lambda, result.best_epoch_tp) + cfg.patience
    assert len(read_metrics(result.metrics_path)) == result.epochs_run
    meta = load(result.checkpoint_path).metadata
    assert meta["epochs_run"] == result.epochs_run and meta["best_epoch_tp"] == result.best_epoch_tp


def test_split_holds_out_whole_episodes(data):
    train, val, kind = split_indices(data, 0.25, seed=5)
    assert kind == "episode"
    assert not set(data["episode"][train]) & set(data["episode"][val])
    assert len(set(data["episode"][val])) == 10
    again = split_indices(data, 0.25, seed=5)
    assert np.array_equal(again[1], val)
    one = {k: v[:50] for k, v in data.items()}  # a single episode: fall back to a sample split
    train1, val1, kind1 = split_indices(one, 0.2, seed=0)
    assert kind1 == "sample" and len(val1) == 10 and len(train1) == 40


def test_bad_data_errors_name_the_problem(data, tmp_path):
    def run(d, **kw):
        return train_policy_networks(d, FAST, seed=0, out_dir=tmp_path, progress=False, **kw)

    missing = {k: v for k, v in data.items() if k not in ("lam", "episode")}
    with pytest.raises(ValueError, match=r"'lam'.*'episode'|missing key"):
        run(missing)
    with pytest.raises(ValueError, match="lam") as info:
        run(missing)
    assert "episode" in str(info.value)
    nan = dict(data, t_p=data["t_p"].copy())
    nan["t_p"][17] = np.nan
    with pytest.raises(ValueError, match=r"'t_p'.*NaN.*sample 17"):
        run(nan)
    nan_obs = dict(data, obs=data["obs"].copy())
    nan_obs["obs"][3, 4] = np.inf
    with pytest.raises(ValueError, match="'obs'"):
        run(nan_obs)
    with pytest.raises(ValueError, match="different lengths"):
        run(dict(data, lam=data["lam"][:-1]))
    with pytest.raises(ValueError, match="empty"):
        run({k: v[:0] for k, v in data.items()})
    with pytest.raises(ValueError, match="prediction_horizon_s"):
        run(data, prediction_horizon_s=0.5)  # t_p up to 0.8 s does not fit a 0.5 s horizon
    with pytest.raises(ValueError, match="inputs"):
        DistillConfig(inputs="absolute")
    with pytest.raises(ConfigError, match="bogus"):
        load_config(None, ["distill.bogus=1"])


def test_checkpoint_errors_name_the_path(tmp_path):
    missing = tmp_path / "nope" / "policy.pt"
    with pytest.raises(FileNotFoundError, match="nope"):
        load(missing)
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"this is not a checkpoint")
    with pytest.raises(ValueError, match="corrupt.pt"):
        NNPolicy.from_checkpoint(corrupt)
    other = tmp_path / "other.pt"
    torch.save({"format": "something-else", "weights": torch.zeros(3)}, other)
    with pytest.raises(ValueError, match="other.pt"):
        load(other)


def test_full_inputs_and_no_validation(data, tmp_path):
    cfg = DistillConfig(hidden=16, batch_size=256, max_epochs=2, inputs="full", val_fraction=0.0)
    result = train_policy_networks(
        data, cfg, seed=1, out_dir=tmp_path, prediction_horizon_s=2.0, progress=False
    )
    assert result.split == "none" and result.n_val == 0 and np.isnan(result.losses["lambda"]["best_val"])
    policy = load(result.checkpoint_path)
    assert policy.inputs == "full" and policy.in_dim == 20 and policy.prediction_horizon_s == 2.0
    with pytest.raises(ValueError, match="entries"):
        policy.predict(data["obs"][0][:10])
    lam, t_p = policy.predict(data["obs"][0])
    assert 0.0 <= lam <= 1.0 and 0.0 <= t_p <= 2.0


def test_an_ensemble_flies_the_mean_of_its_members(data, tmp_path):
    import dataclasses

    from hympc_train.distill import fit_networks
    from hympc_train.nn_policy import NNEnsemble

    cfg = dataclasses.replace(FAST, ensemble=3, max_epochs=5, patience=5)
    result = fit_networks(data, cfg, seed=2, out_dir=tmp_path, prediction_horizon_s=T_P, progress=False)
    ensemble = load(result.checkpoint_path)
    assert isinstance(ensemble, NNEnsemble) and len(ensemble.members) == 3
    members = [load(tmp_path / f"member_{i}" / "policy.pt") for i in range(3)]
    assert [m.metadata["seed"] for m in members] == [2, 3, 4]
    obs = data["obs"][:7]
    lam, t_p = ensemble.predict_batch(obs)
    np.testing.assert_allclose(lam, np.mean([m.predict_batch(obs)[0] for m in members], axis=0))
    assert ensemble.predict(obs[0]) == pytest.approx((lam[0], t_p[0]), abs=1e-6)
    # shipped as one file: the members inside, the same decisions without the member folders
    from hympc_train.nn_policy import embed_ensemble, save_checkpoint

    (tmp_path / "shipped").mkdir()
    save_checkpoint(embed_ensemble(result.checkpoint_path), tmp_path / "shipped" / "hympc-ens.pt")
    shipped = load(tmp_path / "shipped" / "hympc-ens.pt")
    assert isinstance(shipped, NNEnsemble) and len(shipped.members) == 3
    np.testing.assert_array_equal(shipped.predict_batch(obs)[0], lam)
    np.testing.assert_array_equal(shipped.predict_batch(obs)[1], t_p)


def test_a_classifier_head_over_the_tp_grid_flies_its_most_likely_point(data, tmp_path):
    import dataclasses

    cfg = dataclasses.replace(FAST, tp_head="classes", tp_bins=11, max_epochs=20, patience=20)
    bimodal = {**data, "t_p": np.where(np.arange(len(data["t_p"])) % 2 == 0, 0.2, 0.8)}
    result = train_policy_networks(
        bimodal, cfg, seed=0, out_dir=tmp_path, prediction_horizon_s=T_P, progress=False
    )
    policy = load(result.checkpoint_path)
    assert policy.tp_bins == 11
    _, t_p = policy.predict_batch(data["obs"][:50])
    # every decision is a grid point, and one of the two modes (a regression would fly ~0.5)
    np.testing.assert_allclose(t_p * 10, np.round(t_p * 10), atol=1e-9)
    assert set(np.round(t_p, 6)) <= {0.2, 0.8}
    assert policy.predict(data["obs"][0])[1] == pytest.approx(t_p[0])


def test_an_ensemble_of_classifiers_flies_the_most_likely_point_of_their_mean_probabilities(data, tmp_path):
    import dataclasses

    from hympc_train.distill import fit_networks

    cfg = dataclasses.replace(FAST, tp_head="classes", tp_bins=11, ensemble=2, max_epochs=5, patience=5)
    result = fit_networks(data, cfg, seed=0, out_dir=tmp_path, prediction_horizon_s=T_P, progress=False)
    ensemble = load(result.checkpoint_path)
    obs = data["obs"][:40]
    mean_p = np.mean([m.tp_probabilities_batch(obs) for m in ensemble.members], axis=0)
    _, t_p = ensemble.predict_batch(obs)
    np.testing.assert_allclose(t_p, np.argmax(mean_p, axis=1) / 10 * T_P)  # a grid point, never between two
    assert ensemble.predict(obs[3])[1] == pytest.approx(t_p[3])
