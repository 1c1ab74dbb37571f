"""``hympc-train leaderboard`` (hympc_train/leaderboard.py): the plan, the state, the jobs on
the worker pool, a restart after a kill, and the whole board, with a fake ``hympc-train``
(tests/fake_hympc_train.py) in place of the real commands."""

import json
import os
import sys
from pathlib import Path

import pytest

from hympc_train import leaderboard as lb
from hympc_train import leaderboard_status as lbs

FAKE = str(Path(__file__).with_name("fake_hympc_train.py"))


@pytest.fixture
def fake(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(lb.PROGRAM_ENV, f"{sys.executable} {FAKE}")
    return tmp_path


def _calls(folder: Path) -> list[str]:
    return (folder / "calls.txt").read_text().splitlines()


def test_the_state_keeps_the_last_folder_of_a_key(tmp_path):
    state = lb.State(tmp_path / "s.state")
    assert state.get("a") is None
    state.put("a", "runs/x")
    state.put("b", "runs/y")
    state.put("a", "runs/z")
    assert (state.get("a"), state.get("b"), state.get("c")) == ("runs/z", "runs/y", None)


def test_the_plan_is_saved_and_a_restart_with_other_settings_is_an_error(tmp_path):
    state = tmp_path / "s.state"
    plan = lb.load_plan(state, {"runs_ppo": 2, "levels": (1, 3)})
    assert (plan.runs_ppo, plan.levels, plan.runs_sac) == (2, (1, 3), 3)
    assert lb.load_plan(state) == plan  # a restart without options
    assert lb.load_plan(state, {"runs_ppo": 2}) == plan  # or with the same ones
    with pytest.raises(ValueError, match="runs_ppo = 2"):
        lb.load_plan(state, {"runs_ppo": 5})
    state.write_text("ppo1_0 runs/bench/x\n")
    assert lb.load_plan(state, {"runs_ppo": 5}, fresh=True).runs_ppo == 5
    assert state.read_text() == ""
    with pytest.raises(ValueError, match="levels must be among 1-4"):
        lb.Plan(levels=(5,))
    with pytest.raises(FileNotFoundError, match="no levels.csv"):
        lb.Plan(fixed_boards=(str(tmp_path),))


def test_the_jobs_of_a_plan():
    plan = lb.Plan(levels=(1, 4), runs_hympc=2, runs_ppo=1, runs_sac=1, budget=40)
    todo = lb.jobs(plan, threads=1)
    assert [j.key for j in todo] == [
        "hympc1_0",
        "hympc1_1",
        "ppo1_0",
        "sac1_0",
        "hympc4_0",
        "hympc4_1",
        "ppo4_0",
        "sac4_0",
    ]
    search, distill, curve = todo[1].steps
    assert search.argv[:3] == ("search", "--config", "levels/level1") and "seed=1" in search.argv
    assert search.resume == ("search", "--workers", "1", "--resume")
    assert "{search1_1}" in distill.argv and distill.resume == ()  # a distillation starts again
    assert curve.argv[:3] == ("curve", "--distill", "{distill1_1}") and "6" in curve.argv
    assert "bench.eval_episodes=10" in curve.argv and curve.done == "curve_summary.json"
    assert len(lb.jobs(lb.Plan(levels=(1,), curve_points=0), threads=1)[0].steps) == 2
    sac = todo[3].steps[0]
    assert sac.argv[:3] == ("bench", "--agent", "sac") and "500000" in sac.argv and "--eval-freq" in sac.argv


def test_jobs_run_side_by_side_and_a_killed_step_continues_with_its_resume(fake, monkeypatch):
    plan = lb.Plan(levels=(1,), runs_hympc=1, runs_ppo=2, runs_sac=0)
    state_path = fake / "s.state"
    todo = lb.jobs(plan, threads=1)
    monkeypatch.setenv("FAKE_STOP", "seed=1")  # ppo1_1 stops after printing its folder, as if killed
    ended = []
    with pytest.raises(RuntimeError, match=r"1 of 3 jobs failed: .*ppo1_1 failed \(exit 3\).*ppo1_1.log"):
        for key, _, _ in lb.run_jobs(todo, state_path, fake / "logs", 2, 1, "local", None):
            ended.append(key)
    assert sorted(ended) == ["hympc1_0", "ppo1_0"]  # the failure did not stop the other jobs
    monkeypatch.delenv("FAKE_STOP")
    state = lb.State(state_path)
    stopped = state.get("ppo1_1")
    assert stopped is not None and not (fake / stopped / "bench_summary.json").exists()
    done = {key: did for key, _, did in lb.run_jobs(todo, state_path, fake / "logs", 2, 1, "local", None)}
    assert set(done) == {"hympc1_0", "ppo1_0", "ppo1_1"}
    assert done["ppo1_1"] == [f"ppo1_1 continued {stopped}"]
    assert f"bench --resume {stopped}" in _calls(fake)
    distill_argv = json.loads((fake / state.get("distill1_0") / "argv.json").read_text())
    assert distill_argv[distill_argv.index("--data") + 1] == state.get("search1_0")
    walls = lbs.command_walls(fake / "logs", state)
    assert set(walls) == {"search1_0", "distill1_0", "curve1_0", "ppo1_0", "ppo1_1"} and all(
        w >= 0 for w, _ in walls.values()
    )
    assert state.get("curve1_0") == state.get("distill1_0")  # the curve is the distillation's
    assert "# exit 3 after" in (fake / "logs" / "ppo1_1.log").read_text()
    assert "\n# machine: " in (fake / "logs" / "ppo1_1.log").read_text()  # where it ran (hympc_env.machine)
    again = {key: did for key, _, did in lb.run_jobs(todo, state_path, fake / "logs", 1, 1, "local", None)}
    assert all(" done " in d for did in again.values() for d in did)  # a third start does nothing


def test_the_whole_leaderboard_validates_selects_and_flies_the_board(fake):
    plan = lb.load_plan(fake / "s.state", {"levels": (1, 2), "runs_hympc": 1, "runs_ppo": 2, "runs_sac": 1})
    lines = []
    board = lb.Leaderboard(
        plan, fake / "s.state", workers=2, threads=1, eval_workers=2, echo=lines.append
    ).run()
    calls = _calls(fake)
    validation = [c for c in calls if c.startswith("eval") and "eval.seed=300000" in c]
    assert len(validation) == 1 and "--methods hympc-nn@0,ppo@0,ppo@1,sac@0 " in validation[0]
    flown = [c for c in calls if c.startswith("eval") and "eval.seed=300000" not in c]
    assert (
        "--methods random,best-constant,standard-mpc,planner,decider,privileged,hympc-gaussian,hympc-nn@0"
        in flown[0]
    )
    chosen = {(c["level"], c["method"]): c["key"] for c in json.loads((fake / "s_selected.json").read_text())}
    assert chosen[(1, "ppo")] == "ppo@1"  # the fake gives later runs more validation success
    assert (fake / board / "levels.md").is_file() and lines[-1].startswith("leaderboard: ")
    assert f"{fake / 's_board'}/levels.md (every" in lines[-1]
    for name in ("levels.md", "levels.csv", "levels_aggregate.md", "levels_verdicts.md"):  # no fixed boards
        assert (fake / "s_board" / name).is_file(), name
    assert not (fake / "s.state.pid").exists()  # written while it ran, removed at its end
    artefacts = (fake / "s_artifacts.yaml").read_text()
    assert "SwingingGateUnknown-v1" in artefacts and "sac@0:" in artefacts


def test_a_board_that_failed_after_its_tables_is_continued_not_taken_as_done(fake, monkeypatch):
    plan = lb.load_plan(fake / "s.state", {"levels": (1,), "runs_hympc": 1, "runs_ppo": 1, "runs_sac": 0})
    board = lb.Leaderboard(plan, fake / "s.state", workers=1, threads=1, eval_workers=1, echo=lambda _: None)
    monkeypatch.setenv("FAKE_STOP_LATE", "--methods random")  # the board fails in its plots
    with pytest.raises(RuntimeError, match="leaderboard step levels failed"):
        board.run()
    folder = lb.State(fake / "s.state").get("levels")
    assert (fake / folder / "levels.md").is_file() and not (fake / folder / lb.DONE_EVAL).exists()
    monkeypatch.delenv("FAKE_STOP_LATE")
    assert board.run() == folder
    assert f"eval --experiment levels --resume {folder}" in _calls(fake)
    assert (fake / folder / lb.DONE_EVAL).is_file()


def test_the_command_names_bad_options(tmp_path):
    from typer.testing import CliRunner

    from hympc_train.cli import app

    state = str(tmp_path / "s.state")
    result = CliRunner().invoke(app, ["leaderboard", "--state", state, "--backend", "slurm"])
    assert result.exit_code == 2 and "choose local or ray" in result.output
    result = CliRunner().invoke(app, ["leaderboard", "--state", state, "--status", "--runs-ppo", "1"])
    assert result.exit_code == 0 and "| ppo1_0 | - | - |" in result.output and "ppo1_1" not in result.output
    assert "| 4 | PPO | 0 of 1 | 1,000,000 steps x 64 envs | - |" in result.output
    assert not (tmp_path / "s.state.plan.json").exists()  # a status writes nothing
    result = CliRunner().invoke(app, ["leaderboard", "--state", state, "--levels", "1,7"])
    assert result.exit_code == 2 and "levels must be among 1-4" in result.output
    lb.load_plan(tmp_path / "s.state", {"runs_sac": 1})
    result = CliRunner().invoke(app, ["leaderboard", "--state", state, "--runs-sac", "3"])
    assert result.exit_code == 2 and "runs_sac = 1" in result.output and "--fresh" in result.output


def _sets(argv):
    return [argv[i + 1] for i, a in enumerate(argv) if a == "--set"]


def test_every_command_of_the_leaderboard_is_one_the_real_cli_accepts(tmp_path):
    """The jobs' and the evaluations' argv (fresh and resumed) parse with hympc-train's own
    options, and their --config and --set give valid configs: the fake program cannot see a
    renamed option."""
    import typer

    from hympc_train.cli import app
    from hympc_train.config import load_config

    group = typer.main.get_command(app)
    plan = lb.Plan(levels=(1, 3), runs_hympc=1, runs_ppo=1, runs_sac=1)
    board = lb.Leaderboard(plan, tmp_path / "s.state", eval_workers=2)
    steps = [step for job in lb.jobs(plan, threads=1) for step in job.steps] + list(board.eval_steps())
    assert len(steps) == 12
    for step in steps:
        folders = {f"{k}{n}_0": f"runs/{k}/x" for k in ("search", "distill") for n in (1, 3)}
        argv = [a.format(**folders) for a in step.argv]
        for args in (argv, [*step.resume, "runs/x"] if step.resume else None):
            if args is None:
                continue
            command = group.get_command(None, args[0])
            command.make_context(args[0], list(args[1:]))  # a bad option raises click's UsageError
        if "--config" in argv:
            name = argv[argv.index("--config") + 1]
            load_config(lb.__file__.replace("leaderboard.py", f"configs/{name}.yaml"), _sets(argv))
        else:  # (the curve: its run's config with these settings)
            load_config(None, _sets(argv))


def test_the_status_names_every_step_with_its_progress(fake):
    plan = lb.load_plan(fake / "s.state", {"levels": (1,), "runs_hympc": 1, "runs_ppo": 1, "runs_sac": 0})
    board = lb.Leaderboard(plan, fake / "s.state", workers=1, threads=1, echo=lambda line: None)
    assert [r["step"] for r in board.status()] == [
        "search1_0",
        "distill1_0",
        "curve1_0",
        "ppo1_0",
        "validation",
        "levels",
    ]
    assert not any(r["done"] for r in board.status())
    board.train()
    rows = {r["step"]: r for r in board.status()}
    assert rows["search1_0"]["done"] and rows["ppo1_0"]["done"] and not rows["levels"]["done"]
    assert rows["search1_0"]["progress"] == "0 samples, 0 episodes" and rows["ppo1_0"]["wall_min"] >= 0
    table = lbs.status_markdown(board.status())
    assert "| ppo1_0 | runs/bench/run000 | yes |" in table and "| levels | - | - | - | - |" in table
    # a levels run under way: the episodes its log holds
    flying = fake / "runs" / "eval" / "validation-run"
    flying.mkdir(parents=True)
    (flying / "levels_episodes.jsonl").write_text('{"episode": 0}\n{"episode": 1}\n{"episode": 2}\n')
    lb.State(fake / "s.state").put("validation", str(flying))
    rows = {r["step"]: r for r in board.status()}
    assert rows["validation"]["progress"] == "3 episodes flown" and not rows["validation"]["done"]


def test_the_jobs_run_as_ray_tasks(fake):
    """One run per Ray task (a cluster trains them side by side); a local instance here."""
    ray = pytest.importorskip("ray")
    plan = lb.Plan(levels=(1,), runs_hympc=1, runs_ppo=2, runs_sac=0)
    if ray.is_initialized():  # the tasks inherit this process's environment only at ray.init
        ray.shutdown()
    try:
        done = list(lb.run_jobs(lb.jobs(plan, 1), fake / "s.state", fake / "logs", 2, 1, "ray", None))
    finally:
        ray.shutdown()
    assert sorted(key for key, _, _ in done) == ["hympc1_0", "ppo1_0", "ppo1_1"]
    state = lb.State(fake / "s.state")
    assert all(
        (fake / state.get(k) / f).is_file() for k, f in [("distill1_0", "policy.pt"), ("ppo1_1", "model.zip")]
    )


def test_wall_times_count_ended_commands_and_estimate_killed_ones(tmp_path, monkeypatch):
    import os

    monkeypatch.chdir(tmp_path)
    state = lb.State(tmp_path / "s.state")
    folder = tmp_path / "runs" / "bench" / "r0"
    folder.mkdir(parents=True)
    state.put("ppo1_0", "runs/bench/r0")
    (folder / "model.zip").write_text("x")
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "ppo1_0.log").write_text(
        "$ hympc-train bench --agent ppo   # started 2026-12-17T10:00:00\n"
        "run folder: runs/bench/r0\n"
        "| a table line |\n"  # killed: no exit line; it ended when the folder last changed
        "$ hympc-train bench --resume runs/bench/r0   # started 2026-12-17T11:00:00\n"
        "run folder: runs/bench/r0\n"
        "# exit 0 after 600 s\n"
    )
    import datetime as dt

    changed = dt.datetime.fromisoformat("2026-12-17T10:20:00").timestamp()
    os.utime(folder / "model.zip", (changed, changed))
    wall, estimated = lbs.command_walls(logs, state)["ppo1_0"]
    assert wall == pytest.approx(20 * 60 + 600) and estimated


@pytest.mark.skipif(sys.platform != "linux", reason="PR_SET_PDEATHSIG is Linux's")
def test_the_commands_die_with_a_killed_leaderboard(fake, monkeypatch):
    """A session's end may SIGKILL only the leaderboard's own process: its workers and their
    commands must not go on writing into run folders that the next start continues."""
    import os
    import signal
    import subprocess
    import time

    monkeypatch.setenv("FAKE_SLEEP", "60")
    driver = subprocess.Popen(
        [sys.executable, "-m", "hympc_train", "leaderboard", "--state", "s.state", "--levels", "1",
         "--runs-hympc", "0", "--runs-ppo", "2", "--runs-sac", "0", "--workers", "2"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    pids_file = fake / "pids.txt"
    for _ in range(300):
        if pids_file.is_file() and len(pids_file.read_text().split()) == 2:
            break
        time.sleep(0.1)
    pids = [int(p) for p in pids_file.read_text().split()]
    driver.send_signal(signal.SIGKILL)
    driver.wait()

    def alive(pid):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True

    for _ in range(100):
        if not any(alive(p) for p in pids):
            break
        time.sleep(0.1)
    assert not any(alive(p) for p in pids)


def test_recorded_wall_times_come_from_each_run_folder(tmp_path):
    """The runs' own records, summed over their sessions; nothing where a run records none."""
    plan = lb.Plan(levels=(1,), runs_hympc=1, runs_ppo=1, runs_sac=0)
    steps = {s.key: s for job in lb.jobs(plan, 1) for s in job.steps}
    search, distill, bench, levels = (tmp_path / n for n in ("search", "distill", "bench", "levels"))
    for folder in (search, distill, bench, levels):
        folder.mkdir()
        assert lbs.recorded_wall(steps.get(folder.name + "1_0", steps["ppo1_0"]), folder) is None
    (search / "episodes.jsonl").write_text('{"wall_s": 30.5, "samples": 60}\n\n{"wall_s": 12.0}\n')
    (distill / "distill_summary.json").write_text(json.dumps({"wall_time_s": 11.5}))
    (bench / "bench_summary.json").write_text(json.dumps({"training": {"train_wall_s": 4813.0}}))
    (levels / "levels_sessions.json").write_text(json.dumps([{"wall_s": 261.5}, {"wall_s": 3278.5}]))
    assert lbs.recorded_wall(steps["search1_0"], search) == 42.5
    assert lbs.recorded_wall(steps["distill1_0"], distill) == 11.5
    assert lbs.recorded_wall(steps["ppo1_0"], bench) == 4813.0
    validation, _ = lb.Leaderboard(plan, tmp_path / "s.state", workers=1, threads=1).eval_steps()
    assert lbs.recorded_wall(validation, levels) == 3540.0
    row = {"step": "ppo1_0", "folder": "runs/bench/r", "done": True, "progress": "", "wall_min": None}
    assert lbs.status_markdown([{**row, "recorded_min": 80.2}]).endswith(
        "| ppo1_0 | runs/bench/r | yes | - | - | 80.2 |"
    )


def test_the_method_table_counts_complete_runs_and_their_recorded_wall_times():
    plan = lb.Plan(levels=(2,), runs_hympc=2, runs_ppo=3, runs_sac=0, curve_points=0)
    rows = [
        {"step": "search2_0", "done": True, "recorded_min": 50.0},
        {"step": "distill2_0", "done": True, "recorded_min": 0.5},
        {"step": "search2_1", "done": True, "recorded_min": 40.0},  # its distillation not done
        {"step": "distill2_1", "done": False, "recorded_min": None},
        {"step": "ppo2_0", "done": True, "recorded_min": 60.0, "validation": 0.8},
        {"step": "ppo2_1", "done": True, "recorded_min": 70.0, "validation": 0.5},
        {"step": "ppo2_2", "done": True, "recorded_min": 90.0, "validation": 1.0},
    ]
    table = lbs.method_markdown(rows, plan).splitlines()
    assert "last validation success (10 episodes per run)" in table[0]
    assert table[2] == "| 2 | hyMPC (search + distillation) | 1 of 2 | 3000 samples | 50 [50 - 50] | - |"
    assert table[3] == "| 2 | PPO | 3 of 3 | 1,000,000 steps x 64 envs | 70 [60 - 90] | 80 [50 - 100] % |"
    assert len(table) == 4  # no SAC runs planned: no row


def test_a_complete_runs_last_validation_success(tmp_path):
    plan = lb.Plan(levels=(1,), runs_hympc=1, runs_ppo=1, runs_sac=0)
    steps = {s.key: s for job in lb.jobs(plan, threads=1) for s in job.steps}
    bench, distill = tmp_path / "bench", tmp_path / "distill"
    bench.mkdir(), distill.mkdir()
    assert lbs.final_validation(steps["ppo1_0"], bench) is None  # no evaluations yet
    (bench / "evaluations.csv").write_text(
        "timesteps,episodes,success_rate,error_mean_m,time_mean_s\n100000,10,0.3,0.5,1.1\n200000,10,0.7,0.3,1.0\n"
    )
    assert lbs.final_validation(steps["ppo1_0"], bench) == 0.7
    (distill / "validation_curve.csv").write_text(
        "samples,episodes,success_rate,error_mean_m,time_mean_s,wall_s\n3000,10,0.4,0.5,1.1,9\n1500,10,0.9,0.3,1.0,9\n"
    )
    assert lbs.final_validation(steps["curve1_0"], distill) == 0.4  # the most samples: the run's own
    assert lbs.final_validation(steps["distill1_0"], distill) is None


def test_the_training_left_is_each_unfinished_run_at_its_methods_median_less_what_it_did():
    plan = lb.Plan(levels=(1, 2), runs_hympc=1, runs_ppo=2, runs_sac=1, curve_points=0)
    rows = [
        {"step": "search1_0", "done": True, "recorded_min": 50.0},
        {"step": "distill1_0", "done": True, "recorded_min": 1.0},
        {"step": "ppo1_0", "done": True, "recorded_min": 60.0},
        {"step": "ppo1_1", "done": True, "recorded_min": 80.0},
        {"step": "sac1_0", "done": False, "recorded_min": None, "fraction": 0.5},  # no SAC timed
        {"step": "search2_0", "done": False, "recorded_min": None, "fraction": 0.25},
        {"step": "ppo2_0", "done": False, "recorded_min": None, "fraction": 0.0},
    ]
    # level 2: hyMPC 51 x 0.75 + PPO 2 x 70 (the median of level 1's), over 2 workers
    text = lbs.training_left(rows, plan, workers=2)
    assert text.startswith(
        f"Training left: about {(51 * 0.75 + 140) / 60 / 2:.1f} h on 2 workers (5 unfinished"
    )
    assert "3 timed from other levels' runs" in text and "2 of methods with no complete run" in text
    done = [{**r, "done": True, "recorded_min": 1.0} for r in rows]
    done += [{"step": k, "done": True, "recorded_min": 1.0} for k in ("distill2_0", "ppo2_1", "sac2_0")]
    assert lbs.training_left(done, plan, workers=2) == "Training left: none (every training run is complete)."


def test_the_final_phase_is_counted_in_episodes(tmp_path):
    plan = lb.Plan(levels=(1, 2), runs_hympc=1, runs_ppo=2, runs_sac=1, val_episodes=20, episodes=100)
    text = lbs.flights_left([], plan)
    assert "4 runs x 20 episodes on 2 levels (160 episodes)" in text  # 4 x 20 x 2
    # 6 fixed methods and 4 runs x 100 x 2 levels, hyMPC-Gaussian 20 x 2
    assert "6 fixed methods and 4 trained runs x 100 episodes" in text and "(2040 episodes)" in text
    assert "best constant's choice on 20 training episodes" in text and "flown" not in text
    (tmp_path / "levels.csv").write_text("level\n")
    fixed = lb.Plan(levels=(1, 2), runs_hympc=1, runs_ppo=2, runs_sac=1, fixed_boards=(str(tmp_path),))
    rows = [{"step": "validation", "done": True}, {"step": "levels", "done": False}]
    text = lbs.flights_left(rows, fixed)
    assert "(160 episodes, flown)" in text and "(840 episodes)" in text and "fixed methods" not in text


def test_the_scripts_run_with_the_hympc_of_the_leaderboard(tmp_path, monkeypatch):
    # A script's own folder is on its path, the checkout's root is not: without the
    # leaderboard's PYTHONPATH, select_runs.py fails at the very end where hympc is not
    # installed (it happened with an install of another checkout, 2026-12-18).
    calls = []
    monkeypatch.setattr(lb.subprocess, "run", lambda argv, **kw: calls.append((argv, kw)))
    board = lb.Leaderboard(lb.load_plan(tmp_path / "s.state", {"levels": (1,)}), tmp_path / "s.state")
    board._script("select_runs.py", "a", "b", "c")
    (argv, kw), root = calls[0], str(Path(lb.__file__).resolve().parent.parent)
    assert argv[1:] == [str(Path(root) / "scripts" / "select_runs.py"), "a", "b", "c"]
    assert kw["env"]["PYTHONPATH"].split(os.pathsep)[0] == root and kw["check"]


def test_distilled_methods_are_steps_of_each_hympc_run_and_runs_of_the_board(tmp_path):
    plan = lb.Plan(levels=(1,), runs_hympc=2, runs_ppo=1, runs_sac=0, distilled=("hympc-ens", "hympc-ts"))
    job = lb.jobs(plan, threads=1)[1]
    assert [s.key for s in job.steps] == [
        "search1_1",
        "distill1_1",
        "curve1_1",
        "hympc-ens1_1",
        "hympc-ts1_1",
    ]
    ens, ts = job.steps[3:]
    assert ens.argv[:3] == ("distill", "--data", "{search1_1}") and "seed=1" in ens.argv
    assert "distill.ensemble=5" in ens.argv and "dagger.expert=decider" in ts.argv
    assert ts.resume == ("distill", "--resume") and ts.done == "policy.pt"
    board = lb.Leaderboard(plan, tmp_path / "s.state")
    assert board.trained_methods() == [
        "hympc-nn@0",
        "hympc-nn@1",
        "hympc-ens@0",
        "hympc-ens@1",
        "hympc-ts@0",
        "hympc-ts@1",
        "ppo@0",
    ]
    with pytest.raises(ValueError, match="hympc-dager.*hympc-ens"):
        lb.Plan(distilled=("hympc-dager",))


def test_a_board_extended_with_a_distilled_method_flies_only_its_runs(fake):
    """``extend``: a second leaderboard over a finished and packed one, with a distilled method
    more: its runs are the only ones trained and flown, the selection and the board hold every
    run of both."""
    import csv
    import shutil

    first = lb.load_plan(fake / "a.state", {"levels": (1,), "runs_hympc": 2, "runs_ppo": 1, "runs_sac": 0})
    lb.Leaderboard(first, fake / "a.state", workers=1, threads=1, echo=lambda line: None).run()
    (fake / "pack").mkdir()
    shutil.move(fake / "runs", fake / "pack" / "runs")  # as results/levels_leaderboard/ holds it
    for name in ("a.state", "a.state.plan.json"):
        shutil.move(fake / name, fake / "pack" / "runs" / name)
    old = Path("pack/runs/a.state")  # (the test runs in fake/)
    with pytest.raises(ValueError, match="hympc-dager"):
        lb.extend(old, fake / "x.state", {"distilled": ("hympc-dager",)})
    plan = lb.extend(old, fake / "b.state", {"distilled": ("hympc-ens",)})
    assert plan.runs_hympc == 2 and plan.fixed_boards[0].startswith("pack/runs/eval/")
    assert lb.State(fake / "b.state").get("search1_1").startswith("pack/runs/search/")
    assert lb.load_plan(fake / "b.state") == plan  # a restart takes it from there
    before = len(_calls(fake))
    lb.Leaderboard(plan, fake / "b.state", workers=1, threads=1, echo=lambda line: None).run()
    calls = _calls(fake)[before:]
    assert [c.split()[0] for c in calls] == ["distill", "distill", "eval", "eval"]
    assert all("hympc-ens" in c and "--data pack/runs/search/" in c for c in calls[:2])
    assert all("--methods hympc-ens@0,hympc-ens@1 " in c for c in calls[2:])  # nothing else again
    chosen = {c["method"]: c for c in json.loads((fake / "b_selected.json").read_text())}
    assert set(chosen) == {"hympc-nn", "hympc-ens", "ppo"}
    assert chosen["ppo"]["validation_run"] == plan.fixed_validation[0]
    with (fake / "b_board" / "levels.csv").open() as f:
        methods = [r["method"] for r in csv.DictReader(f)]
    assert "hympc-ens@1" in methods and "ppo@0" in methods and "decider" in methods
    assert len(methods) == len(set(methods))
    with pytest.raises(FileExistsError, match="already holds"):
        lb.extend(old, fake / "b.state", {"distilled": ("hympc-ens",)})
