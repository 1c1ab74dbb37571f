"""Property test of the CLI's input handling: generated bad configs and ``--set`` values.

Every case (a wrong type, an out-of-range or non-finite number, an unknown key, a bad choice,
a YAML syntax error), given in a config file or with ``--set``, must make ``hympc-train eval``
exit with code 2, print exactly one line on stderr, no traceback, and make no run folder.
The bad values are derived from each section's fields and declared ranges, so a field added
without validation is found here.
"""

from __future__ import annotations

import dataclasses
import re
import tempfile
import typing
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from hympc_env.gate_models import GATE_MODELS
from hympc_env.validation import field_ranges
from hympc_train.cli import app
from hympc_train.config import _SECTIONS

runner = CliRunner()
SKIPPED = {"env_id", "predictor_path", "levels_artifacts", "ray_address"}
"""Paths and addresses: any string is a valid value until it is used."""


def _ranges(cls: type) -> dict[str, str]:
    return field_ranges(cls)


def _violations(spec: str, as_int: bool, k: int) -> list[float]:
    """Numbers that break the range ``spec`` (``k`` >= 0 moves them further out)."""
    m = re.fullmatch(r"(>=|>|<=|<) (\S+)", spec)
    if m:
        op, b = m.group(1), float(m.group(2))
        out = {">=": b - 1 - k, ">": b - k, "<=": b + 1 + k, "<": b + k}[op]
        return [out]
    m = re.fullmatch(r"([\[(])(\S+), (\S+)([\])])", spec)
    lo, hi = float(m.group(2)), float(m.group(3))
    low = lo - 1 - k if m.group(1) == "[" else lo - k
    high = hi + 1 + k if m.group(4) == "]" else hi + k
    return [low, high]


def _bad_values(cls: type, name: str, hint, default, k: int) -> list:
    """Values of field ``name`` that validation must reject."""
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    bad: list = [{"a": 1}]  # a mapping fits no field
    if origin is typing.Literal:
        bad.append(f"not-{args[0]}-{k}")
    elif hint is bool:
        bad.append(2 + k)
    elif hint in (int, float) or (origin is not tuple and set(args) & {int, float}):
        bad += ["fast", [1, 2]]
        if float in (hint, *args):
            bad += [float("nan"), float("inf")]
        spec = _ranges(cls).get(name)
        if spec is not None:
            as_int = int in (hint, *args) and float not in (hint, *args)
            bad += [int(v) if as_int else v for v in _violations(spec, as_int, k)]
    elif hint is str:
        bad.append([1, 2])
    elif isinstance(default, tuple) and default and isinstance(default[0], int | float):
        bad.append("fast")
        spec = _ranges(cls).get(name)
        if spec is not None:
            bad.append([_violations(spec, False, k)[0], *default[1:]])
    return bad


def _fields(section: str, cls: type):
    """``(key, its dataclass, field)`` of every field of a section; for ``env`` also every gate
    model's own parameter (key ``gate_<model>_<field>``, checked by the model's dataclass)."""
    for f in dataclasses.fields(cls):
        yield f.name, cls, f
    if section == "env":
        for gate in GATE_MODELS.values():
            for f in dataclasses.fields(gate.params) if gate.params is not None else ():
                yield gate.keyword(f.name), gate.params, f


def _cases() -> list[tuple[str, str]]:
    cases = []
    for section, cls in _SECTIONS.items():
        for key, owner, f in _fields(section, cls):
            if key in SKIPPED:
                continue
            hint = typing.get_type_hints(owner)[f.name]
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            for k in (0, 3):
                for value in _bad_values(owner, f.name, hint, default, k):
                    cases.append((f"{section}.{key}", yaml.safe_dump(value, default_flow_style=True)))
        cases.append((f"{section}.not_a_key", "1"))
    cases += [("seed", "-1"), ("seed", "1.5"), ("level", "7"), ("levl", "1"), ("env", "3")]
    return [(key, text.strip().removesuffix("...").strip()) for key, text in cases]


CASES = _cases()
YAML_ERRORS = ["env: [1, 2", "env:\n  dt_s: 1\n   horizon_steps: 3", "a: b: c", "- x\ny: 1", "env: {dt_s: }}"]


def _check_one_line_exit_2(args: list[str], root: Path) -> None:
    """``root``: where the run folders of the current folder would go (``run.root`` = runs)."""
    result = runner.invoke(app, ["eval", "--policy", "standard-mpc", *args])
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.exit_code == 2, (args, result.exit_code, result.output)
    assert len(lines) == 1, (args, result.stderr)
    assert "Traceback" not in result.output
    assert not root.exists() or not any(root.iterdir()), f"run folder made for {args}"


UNBOUNDED = {
    "env": {
        "thrust_min_mps2",  # checked against thrust_max_mps2
        "gate_pivot_m",
        "drone_start_m",
        "gate_theta_min_rad",  # checked against gate_theta_max_rad
        "gate_sliding_amplitude_m",  # pairs: checked as 0 < min <= max
        "gate_sliding_frequency_hz",
        "box_z_min_m",  # checked against box_z_max_m
        "box_z_max_m",
        "reward_failure_penalty",  # reward terms: any sign is a valid design
        "pass_bonus",
        "miss_penalty",
        "crash_penalty",
        "time_cost_per_step",
    },
    "eval": {"constant_decision"},  # checked as lambda in [0, 1], t_p >= 0
}
"""Numeric fields without a declared range, each for a reason."""


def test_every_number_has_a_range_or_a_reason():
    for section, cls in _SECTIONS.items():
        for key, owner, f in _fields(section, cls):
            hint = typing.get_type_hints(owner)[f.name]
            args = typing.get_args(hint)
            numeric = hint in (int, float) or bool(set(args) & {int, float})
            if numeric and f.name not in _ranges(owner):
                assert key in UNBOUNDED.get(section, ()), f"{section}.{key} has no range"


def test_the_cases_cover_every_section():
    assert {key.split(".")[0] for key, _ in CASES} >= set(_SECTIONS)
    assert len(CASES) > 300


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=st.sampled_from(CASES), in_file=st.booleans())
def test_bad_value_is_one_line_and_exit_2(case, in_file, monkeypatch):
    key, text = case
    with tempfile.TemporaryDirectory() as tmp, monkeypatch.context() as patch:
        tmp = Path(tmp)
        patch.chdir(tmp)  # a stray default ./runs would show up here (undone before tmp goes)
        if in_file:
            *sections, last = key.split(".")
            doc = f"{last}: {text}"
            for section in reversed(sections):
                doc = f"{section}:\n" + "\n".join("  " + line for line in doc.splitlines())
            (tmp / "bad.yaml").write_text(doc + "\n")
            args = ["--config", str(tmp / "bad.yaml")]
        else:
            args = ["--set", f"{key}={text}"]
        _check_one_line_exit_2(args, tmp / "runs")
        assert not (tmp / "runs").exists()


@pytest.mark.parametrize("text", YAML_ERRORS)
def test_yaml_syntax_error_is_one_line_with_its_line(text, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.yaml").write_text(text + "\n")
    _check_one_line_exit_2(["--config", str(tmp_path / "bad.yaml")], tmp_path / "runs")
    result = runner.invoke(app, ["eval", "--policy", "standard-mpc", "--config", str(tmp_path / "bad.yaml")])
    assert re.search(r"bad\.yaml:\d+(:\d+)?: ", result.stderr), result.stderr


def test_errors_name_the_key_its_source_and_what_is_allowed(tmp_path):
    (tmp_path / "c.yaml").write_text("seed: 1\neval:\n  episodes: 0\n")
    cases = {
        (
            "--config",
            str(tmp_path / "c.yaml"),
        ): f"{tmp_path / 'c.yaml'}:3: eval.episodes: must be >= 1, got 0",
        ("--set", "env.thrust_factr=1"): "--set env.thrust_factr=1: env.thrust_factr: unknown key; "
        "did you mean 'thrust_factor'?",
        (
            "--set",
            "env.predictor=nope",
        ): "env.predictor: must be one of 'mlp', 'oracle', 'constant_velocity', got 'nope'",
        ("--episodes", "0"): "--episodes 0: eval.episodes: must be >= 1, got 0",
        ("--set", "search.zeta=-1"): "search.zeta: must be >= 0, got -1.0",
    }
    for args, expected in cases.items():
        result = runner.invoke(app, ["eval", "--policy", "standard-mpc", *args])
        assert result.exit_code == 2 and expected in result.stderr, (args, result.stderr)


def test_unreadable_checkpoints_are_one_line(tmp_path):
    bad = tmp_path / "policy.pt"
    bad.write_bytes(b"not a checkpoint")
    for args in (
        ["--policy", str(bad)],
        ["--policy", "hympc-nn", "--checkpoint", str(bad)],
        ["--policy", "high-mpc", "--gate-predictor", str(bad)],
    ):
        result = runner.invoke(app, ["eval", *args, "--set", f"run.root={tmp_path / 'runs'}"])
        assert result.exit_code == 2, result.output
        assert len(result.stderr.strip().splitlines()) == 1 and str(bad) in result.stderr
        assert not (tmp_path / "runs").exists()
