"""The ``hympc-train`` command line (typer).

    hympc-train search  [--config F] [--set k.sub=v]... [--workers K] [--resume RUN_DIR]
    hympc-train distill --data RUN_DIR [--config F] [--set ...]
    hympc-train eval    --policy NAME|CHECKPOINT [--config F] [--set ...] [--episodes E]
    hympc-train eval    --experiment policies|distance|thrust|multigate|predictor|levels
                        [--checkpoint policy.pt] [--methods a,b] [--workers K] [--video]
    hympc-train bench   --agent ppo|sac|td3|model.zip|module:callable [--timesteps N] [--n-envs K]
    hympc-train eval    --agent model.zip|module:callable|file.py:callable
    hympc-train fly     (the env's flight check)

``search``, ``eval`` and ``bench`` fly their episodes on ``--backend local`` (``--workers``
processes, the default) or ``--backend ray`` (``--workers`` Ray actors on a local Ray instance,
or on the cluster at ``--address auto|ray://host:10001``); the results are the same.

Every command writes a run folder ``runs/<command>/<timestamp>_<name>_s<seed>/`` with the
resolved ``config.yaml`` and ``meta.json`` (versions, git commit) next to its results.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape

from hympc_env.validation import ConfigError, first_line
from hympc_train import jsonio
from hympc_train.registry import ALGOS, EXPERIMENTS, POLICIES, missing_requirement

app = typer.Typer(add_completion=False, no_args_is_help=True, help="hyMPC training and evaluation.")
console = Console(stderr=True, soft_wrap=True)

ConfigOpt = typer.Option(
    None,
    "--config",
    "-c",
    help="YAML config file, or a shipped config's name: paper, smoke, multigate, levels/agile, "
    "levels/unknown, levels/course, levels/windy (levels/level1..4).",
)
SetOpt = typer.Option(
    None, "--set", "-s", help="Override, e.g. --set search.budget_samples=100 (repeatable)."
)


BackendOpt = typer.Option(
    None, help="Where episodes fly: local (worker processes) or ray (Ray actors) (default: run.backend)."
)
AddressOpt = typer.Option(
    None,
    "--address",
    help="Ray cluster of --backend ray: auto or ray://host:10001 (default: run.ray_address; "
    "none: start a local Ray instance).",
)


def _fail(message: str, code: int = 2):
    """Print ``error: message`` (one line, on stderr) and exit with ``code``."""
    console.print(f"[red]error:[/red] {escape(message)}")
    raise typer.Exit(code)


def _with_backend(cfg, backend: str | None, address: str | None):
    """``cfg`` with ``--backend``/``--address`` applied to ``run``; exit 2 on a bad backend."""
    import dataclasses

    from hympc_train.parallel import check_backend

    run = cfg.run
    try:
        check_backend(run.backend if backend is None else backend)
    except (ValueError, ImportError) as exc:
        _fail(str(exc))
    run = dataclasses.replace(
        run,
        backend=run.backend if backend is None else backend,
        ray_address=run.ray_address if address is None else address,
    )
    if run.backend != "ray" and address is not None:
        console.print("[yellow]--address is for --backend ray; ignored[/yellow]")
    return dataclasses.replace(cfg, run=run)


def _load(config: Path | None, sets: list[str] | None, **options):
    """The config of ``--config``/``--set`` and of the options given (``name=(key, value)``);
    a bad one is a one-line error and exit 2, before any run folder exists."""
    from hympc_train.config import load_config

    given = {
        key: (f"--{name.replace('_', '-')}", value)
        for name, (key, value) in options.items()
        if value is not None
    }
    try:
        cfg = load_config(config, sets or [], given)
    except ConfigError as exc:
        console.print(f"[red]config error:[/red] {escape(str(exc))}")
        raise typer.Exit(2) from None
    if cfg.env_id is not None:
        from hympc_train.env_setup import registered_spec

        try:
            registered_spec(cfg.env_id)
        except Exception as exc:  # gymnasium's NameNotFound, ModuleNotFoundError, ...
            reason = first_line(exc)
            _fail(f"env_id {cfg.env_id!r} is not a registered env ({reason})")
    return cfg


def _seed_everything(seed: int) -> None:
    """Seed the global generators some libraries fall back on; hympc's own code draws from
    generators seeded explicitly (env resets, the search, torch in distillation)."""
    import random

    import torch

    random.seed(seed)
    torch.manual_seed(seed)


def _print_version(value: bool) -> None:
    if value:
        from importlib.metadata import PackageNotFoundError, version

        try:
            typer.echo(f"hympc {version('hympc')}")
        except PackageNotFoundError:
            typer.echo("hympc (not installed)")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_print_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """hyMPC training and evaluation on the SwingingGate environments."""


@app.command()
def search(
    config: Path | None = ConfigOpt,
    set_: list[str] | None = SetOpt,
    workers: int | None = typer.Option(None, help="Local worker processes (default: search.workers)."),
    resume: Path | None = typer.Option(None, help="Continue the interrupted run in this folder."),
    budget: int | None = typer.Option(None, help="Samples to collect (default: search.budget_samples)."),
    backend: str | None = BackendOpt,
    address: str | None = AddressOpt,
) -> None:
    """Collect Algorithm 2's dataset with Algorithm 1 at every control step."""
    from hympc_train.collect import collect
    from hympc_train.runs import new_run_dir, write_meta

    if resume is not None:
        if not (resume / "config.yaml").is_file():
            console.print(f"[red]error:[/red] {resume} is not a search run folder (no config.yaml)")
            raise typer.Exit(2)
        if config is not None or set_:
            console.print(
                "[yellow]--resume uses the run's own config.yaml; --config/--set are ignored[/yellow]"
            )
        cfg = _with_backend(_load(resume / "config.yaml", None), backend, address)
        run_dir = resume
        write_meta(run_dir, "search --resume")
    else:
        cfg = _load(
            config, set_, budget=("search.budget_samples", budget), workers=("search.workers", workers)
        )
        cfg = _with_backend(cfg, backend, address)
        run_dir = new_run_dir(cfg, "search")
    _seed_everything(cfg.seed)
    typer.echo(f"run folder: {run_dir}")
    summary = collect(cfg, run_dir, workers=workers)
    typer.echo(
        f"dataset: {summary['samples']}/{summary['budget']} samples from {summary['episodes']} episodes "
        f"in {summary['wall_s']:.1f} s -> {run_dir / 'data'}"
    )


@app.command()
def distill(
    data: Path | None = typer.Option(None, help="Search run folder (or its data/ folder)."),
    config: Path | None = ConfigOpt,
    set_: list[str] | None = SetOpt,
    resume: Path | None = typer.Option(
        None, help="Continue a distillation run folder (its own config and data; the dagger recipe's rounds)."
    ),
) -> None:
    """Train MLP_theta: o -> lambda and MLP_rho: o -> t_p on a collected dataset, with the
    recipe ``distill.recipe`` (``paper``: once on the search's data; ``dagger``: then round
    after round on labels of the networks' own states)."""
    import numpy

    from hympc_train.dataset import load_dataset
    from hympc_train.recipes import run_recipe
    from hympc_train.runs import new_run_dir, write_meta

    if resume is not None:
        source = resume / "data_source.txt"
        if not (resume / "config.yaml").is_file() or not source.is_file():
            _fail(f"--resume {resume}: not a distillation run folder (no config.yaml or data_source.txt)")
        if config is not None or set_ or data is not None:
            console.print(
                "[yellow]--resume uses the run's own config.yaml and data; "
                "--data/--config/--set are ignored[/yellow]"
            )
        cfg, run_dir = _load(resume / "config.yaml", None), resume
        data = None if source.read_text().strip() == NO_DATA else Path(source.read_text().strip())
        write_meta(run_dir, "distill --resume")
    else:
        cfg = _load(config, set_)
        taught = cfg.distill.recipe == "dagger" and cfg.dagger.expert == "decider"
        if data is None and not taught:
            _fail(
                "distill needs --data (a search run folder) or --resume (a distillation run folder); "
                "only the teacher-student recipe (distill.recipe=dagger, dagger.expert=decider) "
                "needs no search"
            )
    try:
        arrays = {"lam": numpy.zeros(0)} if data is None else load_dataset(data)
    except FileNotFoundError as exc:
        console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(2) from None
    if resume is None:
        run_dir = new_run_dir(cfg, "distill")
        (run_dir / "data_source.txt").write_text(
            (NO_DATA if data is None else str(Path(data).resolve())) + "\n"
        )
    _seed_everything(cfg.seed)
    typer.echo(f"run folder: {run_dir}")
    source_text = (
        "no search data (the decider's labels only)"
        if data is None
        else f"{arrays['lam'].shape[0]} samples from {data}"
    )
    typer.echo(f"{source_text}; recipe {cfg.distill.recipe}")
    summary = run_recipe(cfg, arrays, run_dir, cfg.run.progress)
    typer.echo(f"checkpoint: {run_dir / 'policy.pt'}")
    typer.echo(jsonio.dumps(summary))


NO_DATA = "-"
"""``data_source.txt`` of a distillation without search data (teacher-student)."""


@app.command()
def curve(
    distill: Path = typer.Option(..., help="Distillation run folder (hympc-train distill)."),
    points: int = typer.Option(6, help="Points: the first N i / points samples, i = 1..points."),
    episodes: int | None = typer.Option(
        None, help="Validation episodes per point (default: bench.eval_episodes)."
    ),
    workers: int = typer.Option(1, help="Local worker processes of the flights."),
    set_: list[str] | None = SetOpt,
) -> None:
    """hyMPC-NN's validation learning curve: distil again from the first samples of the run's
    search and fly each on validation seeds (hympc_train/distill_curve.py). Run it again after
    a kill: it flies the points not done."""
    from hympc_train.distill_curve import TABLE, distill_curve

    config = distill / "config.yaml"
    if not config.is_file():
        _fail(f"--distill {distill}: no config.yaml (not a hympc-train distill run folder)")
    cfg = _load(config, set_)
    _seed_everything(cfg.seed)
    typer.echo(f"run folder: {distill}")
    try:
        rows = distill_curve(
            cfg,
            distill,
            points,
            cfg.bench.eval_episodes if episodes is None else episodes,
            workers,
            typer.echo,
        )
    except (FileNotFoundError, ValueError) as exc:
        _fail(str(exc))
    typer.echo(f"{len(rows)} points -> {distill / TABLE}")


@app.command("eval")
def eval_(
    policy: str | None = typer.Option(
        None,
        help=f"{POLICIES.choices(nameable=True)}, or a policy.pt checkpoint.",
    ),
    experiment: str | None = typer.Option(
        None,
        help="Run an experiment instead: " + "; ".join(f"{e.name} ({e.summary})" for e in EXPERIMENTS) + ".",
    ),
    agent: str | None = typer.Option(
        None, help="Evaluate an outside agent: SB3 model.zip, module:callable or file.py:callable."
    ),
    checkpoint: Path | None = typer.Option(None, help="Checkpoint for hympc-nn (from hympc-train distill)."),
    config: Path | None = ConfigOpt,
    set_: list[str] | None = SetOpt,
    episodes: int | None = typer.Option(
        None, help="Episodes (per cell for experiments; default: eval.episodes)."
    ),
    workers: int | None = typer.Option(None, help="Local worker processes (default: eval.workers)."),
    gate_predictor: Path | None = typer.Option(
        None, help="Pre-trained gate predictor (default: watch the gate first, in the run folder)."
    ),
    methods: str | None = typer.Option(
        None, help="Comma-separated methods of --experiment (default: the experiments.*_methods config)."
    ),
    video: bool = typer.Option(
        False, help="With --experiment: also write a GIF of episode 0 of the first cell."
    ),
    resume: Path | None = typer.Option(
        None,
        help="With --experiment: continue the run in this folder (its config.yaml; --set may "
        "change only the experiment's methods, eval.workers and run.*, and for levels "
        "experiments.levels*), flying only the episodes its <name>_episodes.jsonl does not hold "
        "yet; --methods may add methods.",
    ),
    backend: str | None = BackendOpt,
    address: str | None = AddressOpt,
) -> None:
    """Fly seeded episodes with a policy, or run one of the paper's experiments; save the metrics."""
    from hympc_train.evaluate import MARKDOWN_HEADER, evaluate, markdown_row
    from hympc_train.runs import new_run_dir

    if sum(x is not None for x in (policy, experiment, agent)) != 1:
        _fail("give exactly one of --policy NAME|CHECKPOINT, --experiment NAME or --agent SPEC")
    if checkpoint is not None:
        _check_checkpoint(checkpoint)
    if gate_predictor is not None:
        _check_gate_predictor(gate_predictor)
    if experiment is not None and experiment not in EXPERIMENTS:
        _fail(f"unknown experiment {experiment!r}; choose one of {EXPERIMENTS.choices()}")
    if resume is not None:
        cfg = _with_backend(_resume_config(resume, experiment, config, set_), backend, address)
    else:
        options = {"episodes": ("eval.episodes", episodes), "workers": ("eval.workers", workers)}
        cfg = _with_backend(_load(config, set_, **options), backend, address)
    method_list = [m.strip() for m in methods.split(",") if m.strip()] if methods else None
    if resume is not None:
        method_list, checkpoint, gate_predictor = _resumed_request(
            resume, experiment, method_list, checkpoint, gate_predictor
        )
    reads_checkpoint = experiment is None or EXPERIMENTS.get(experiment).checkpoint
    if checkpoint is None and reads_checkpoint and agent is None:
        checkpoint = _shipped_checkpoint(cfg, policy, experiment, method_list)
    if experiment is not None:
        from hympc_train.experiments import check_request

        try:
            check_request(cfg, experiment, method_list, None if checkpoint is None else str(checkpoint))
        except (ConfigError, FileNotFoundError, ValueError) as exc:
            _fail(str(exc))
        _run_experiment(
            cfg, experiment, checkpoint, gate_predictor, episodes, workers, method_list, video, resume
        )
        return
    if agent is not None:
        _check_agent(agent)
        policy = "agent"
    assert policy is not None
    name = policy
    if policy not in POLICIES:
        path = Path(policy)
        if not path.exists():
            _fail(
                f"--policy {policy!r} is neither a policy name ({POLICIES.choices(nameable=True)}) "
                "nor an existing checkpoint"
            )
        name, checkpoint = POLICIES.names(needs="checkpoint")[0], path
        _check_checkpoint(path)
    provided = {"constant"} | ({"checkpoint"} if checkpoint is not None else set())
    provided |= {"agent"} if agent is not None else set()
    problem = missing_requirement(name, provided)
    if problem is not None:
        _fail(problem)
    run_dir = new_run_dir(cfg, "eval")
    _seed_everything(cfg.seed)
    typer.echo(f"run folder: {run_dir}")
    from hympc_train.agents import AgentError

    try:
        summary, _ = evaluate(
            cfg,
            run_dir,
            name,
            checkpoint=str(checkpoint) if checkpoint is not None else None,
            gate_predictor=str(gate_predictor) if gate_predictor is not None else None,
            episodes=episodes,
            workers=workers,
            agent=agent,
        )
    except AgentError as exc:
        console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(2) from None
    typer.echo(MARKDOWN_HEADER + "\n" + markdown_row(summary))
    typer.echo(f"wall time {summary['wall_s']:.1f} s; results in {run_dir}")


def _shipped_checkpoint(cfg, policy: str | None, experiment: str | None, methods: list[str] | None):
    """The shipped hympc-nn networks of the run's env id when a method needs a checkpoint and
    none was given (said on the output), else None."""
    needs = set(POLICIES.names(needs="checkpoint"))
    if experiment is not None:
        entry = EXPERIMENTS.get(experiment)
        chosen = methods or list(getattr(cfg.experiments, entry.methods_key or "", ()) or ())
        if not needs & set(chosen):
            return None
    elif policy not in needs:
        return None
    from hympc_env.pretrained import find, policy_kind
    from hympc_train.env_setup import env_id_for

    env_id = env_id_for(cfg).split(":")[-1]
    path = find(env_id, policy_kind(policy))
    if path is not None:
        typer.echo(f"{policy or 'hympc-nn'}: the shipped networks for {env_id} ({path})")
    return path


def _check_checkpoint(path: Path) -> None:
    """A ``policy.pt`` that cannot be read is a one-line error before any run folder."""
    from hympc_train.nn_policy import load

    try:
        load(path)
    except (FileNotFoundError, ValueError) as exc:
        _fail(first_line(exc))


def _check_gate_predictor(path: Path) -> None:
    """A gate predictor file (or, for several gates, a ``.g<i>`` set) that cannot be read is a
    one-line error before any run folder."""
    from hympc_env.predictors import check_predictor_file

    try:
        check_predictor_file(path)
    except (FileNotFoundError, ValueError) as exc:
        _fail(first_line(exc))


def _check_agent(agent: str) -> None:
    """Load the agent once here so that a bad spec is a clear error before any run folder."""
    from hympc_train.agents import AgentError, load_agent

    try:
        load_agent(agent)
    except AgentError as exc:
        console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(2) from None


@app.command("bench")
def bench_(
    agent: str | None = typer.Option(
        None, help=f"{ALGOS.choices()} (trained here), or a model.zip / module:callable to evaluate."
    ),
    timesteps: int | None = typer.Option(None, help="Training steps (default: bench.timesteps)."),
    n_envs: int | None = typer.Option(
        None, help="Parallel training envs (default: bench.n_envs; bench.vec_env says how they run)."
    ),
    eval_freq: int | None = typer.Option(
        None,
        help="Evaluate on validation seeds (disjoint from the protocol's) every this many steps, "
        "to TensorBoard and evaluations.csv, keeping best_model.zip (default: bench.eval_freq; 0 = never).",
    ),
    config: Path | None = ConfigOpt,
    set_: list[str] | None = SetOpt,
    episodes: int | None = typer.Option(None, help="Evaluation episodes (default: eval.episodes)."),
    workers: int | None = typer.Option(None, help="Evaluation worker processes (default: eval.workers)."),
    gate_predictor: Path | None = typer.Option(
        None, help="Pre-trained gate predictor (default: watch the gate first, in the run folder)."
    ),
    backend: str | None = typer.Option(
        None, help="Where the evaluation episodes fly: local or ray (default: run.backend)."
    ),
    address: str | None = AddressOpt,
    resume: Path | None = typer.Option(
        None, help="Continue the interrupted training run in this folder (its own config and agent)."
    ),
) -> None:
    """Train a Stable-Baselines3 agent on the config's id and evaluate it on the eval protocol."""
    import dataclasses

    from hympc_train.evaluate import MARKDOWN_HEADER, evaluate, markdown_row
    from hympc_train.runs import new_run_dir

    if resume is not None:
        return _bench_resume(resume, backend, address)
    if agent is None:
        _fail(f"give --agent ({ALGOS.choices()}, a model.zip or module:callable), or --resume RUN_DIR")

    if gate_predictor is not None:
        _check_gate_predictor(gate_predictor)
    algo = agent.lower()
    trains = algo in ALGOS
    if not trains and ":" not in agent and not agent.endswith(".zip"):
        _fail(f"unknown agent {agent!r}: choose {ALGOS.choices()}, a model.zip or module:callable")
    if not trains:
        _check_agent(agent)
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        if trains:
            console.print("[red]error:[/red] bench needs Stable-Baselines3: pip install 'hympc\\[sb3]'")
            raise typer.Exit(2) from None
    options = {
        "timesteps": ("bench.timesteps", timesteps),
        "n_envs": ("bench.n_envs", n_envs),
        "eval_freq": ("bench.eval_freq", eval_freq),
        "episodes": ("eval.episodes", episodes),
        "workers": ("eval.workers", workers),
    }
    cfg = _with_backend(_load(config, set_, **options), backend, address)
    from hympc_train.agents import agent_label, safe_filename

    label = algo if trains else safe_filename(agent_label(agent))
    cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, name=f"{cfg.run.name}-{label}"))
    run_dir = new_run_dir(cfg, "bench")
    _seed_everything(cfg.seed)
    typer.echo(f"run folder: {run_dir}")
    gp = str(gate_predictor) if gate_predictor is not None else None
    if trains:
        request = {"agent": algo, "timesteps": timesteps, "n_envs": n_envs, "gate_predictor": gp}
        request.update(episodes=episodes, workers=workers)
        (run_dir / "bench_request.json").write_text(json.dumps(request, indent=2))

        summary = _train_and_report(cfg, run_dir, request)
    else:
        summary, _ = evaluate(
            cfg, run_dir, "agent", agent=agent, gate_predictor=gp, episodes=episodes, workers=workers
        )
    typer.echo(MARKDOWN_HEADER + "\n" + markdown_row(summary))
    typer.echo(f"evaluation wall time {summary['wall_s']:.1f} s; results in {run_dir}")


def _bench_resume(resume: Path, backend: str | None, address: str | None) -> None:
    """``bench --resume RUN_DIR``: the run's config and request, training continued from its
    last resume point (:mod:`hympc_train.sb3_resume`), then the evaluation."""
    from hympc_train.evaluate import MARKDOWN_HEADER, markdown_row
    from hympc_train.runs import write_meta

    request_file = resume / "bench_request.json"
    if not (resume / "config.yaml").is_file() or not request_file.is_file():
        _fail(f"{resume} is not a bench training run folder (no config.yaml and bench_request.json)")
    request = json.loads(request_file.read_text())
    cfg = _with_backend(_load(resume / "config.yaml", None), backend, address)
    write_meta(resume, "bench --resume")
    typer.echo(f"run folder: {resume}")
    summary = _train_and_report(cfg, resume, request, resume=True)
    typer.echo(MARKDOWN_HEADER + "\n" + markdown_row(summary))
    typer.echo(f"evaluation wall time {summary['wall_s']:.1f} s; results in {resume}")


def _train_and_report(cfg, run_dir: Path, request: dict, resume: bool = False) -> dict:
    """``bench`` with a run's request (``bench_request.json``): train (or resume), evaluate,
    print the training line; a ValueError is a one-line error, exit 2."""
    from hympc_train.bench import bench

    r = request
    try:
        summary = bench(
            cfg, run_dir, r["agent"], r["timesteps"], r["n_envs"], r["gate_predictor"], r["episodes"],
            r["workers"], resume=resume,
        )  # fmt: skip
    except ValueError as exc:
        console.print(f"[red]error:[/red] {escape(str(exc))}")
        raise typer.Exit(2) from None
    training = summary["training"]
    typer.echo(
        f"trained {r['agent']} for {training['timesteps']} steps on {training['n_envs']} envs in "
        f"{training['train_wall_s']:.1f} s -> {run_dir / 'model.zip'}"
    )
    return summary


_RESUMABLE_KEYS = ("eval.workers", "run.")


def _resume_config(resume: Path, experiment: str | None, config: Path | None, sets):
    """The config of the run in ``resume``, with the few ``--set`` changes a resume allows."""
    if experiment is None:
        _fail("--resume continues an experiment: give --experiment NAME")
    entry = EXPERIMENTS.get(experiment)
    if not (resume / "config.yaml").is_file() or not (resume / entry.log_name).is_file():
        _fail(f"{resume} is not a {experiment} run folder (no config.yaml or {entry.log_name})")
    if config is not None:
        console.print("[yellow]--resume uses the run's own config.yaml; --config is ignored[/yellow]")
    methods = () if entry.methods_key is None else (f"experiments.{entry.methods_key}",)
    allowed = (*methods, *entry.resume_keys, *_RESUMABLE_KEYS)
    bad = [s for s in sets or [] if not s.split("=", 1)[0].strip().startswith(allowed)]
    if bad:
        shown = ", ".join(k + "*" if k.endswith(".") or k in entry.resume_keys else k for k in allowed)
        console.print(
            f"[red]error:[/red] --resume may not change {bad}: the episodes already flown would no "
            f"longer match (allowed: {shown})"
        )
        raise typer.Exit(2)
    return _load(resume / "config.yaml", sets)


def _request_file(run_dir: Path, experiment: str) -> Path:
    return run_dir / f"{experiment}_request.json"


def _resumed_request(resume: Path, experiment, methods, checkpoint, gate_predictor):
    """The methods, checkpoint and gate predictor of a resumed run: what its
    ``<name>_request.json`` recorded unless given again (new methods may be given; another
    checkpoint or gate predictor is an error: the episodes flown would no longer match)."""
    file = _request_file(resume, experiment)
    if not file.is_file():  # a run from before the request was recorded
        return methods, checkpoint, gate_predictor
    asked = json.loads(file.read_text())
    given = {"checkpoint": checkpoint, "gate_predictor": gate_predictor}
    for key, value in given.items():
        if value is not None and asked.get(key) is not None and str(value) != asked[key]:
            flag = "--" + key.replace("_", "-")
            _fail(f"--resume: the run flew {flag} {asked[key]}, not {value}")
    kept = {k: v if v is not None or asked.get(k) is None else Path(asked[k]) for k, v in given.items()}
    return methods or asked.get("methods"), kept["checkpoint"], kept["gate_predictor"]


def _run_experiment(
    cfg, experiment, checkpoint, gate_predictor, episodes, workers, methods, video, resume=None
) -> None:
    import dataclasses

    from hympc_train.experiments import run_experiment
    from hympc_train.runs import new_run_dir, write_meta

    if resume is not None:
        run_dir = resume
        write_meta(run_dir, "eval --resume")
    else:
        cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, name=f"{cfg.run.name}-{experiment}"))
        run_dir = new_run_dir(cfg, "eval")
    asked = {
        "methods": methods,
        "checkpoint": None if checkpoint is None else str(checkpoint),
        "gate_predictor": None if gate_predictor is None else str(gate_predictor),
    }
    _request_file(run_dir, experiment).write_text(jsonio.dumps(asked, indent=2))  # what a resume flies
    _seed_everything(cfg.seed)
    typer.echo(f"run folder: {run_dir}")
    out = run_experiment(
        cfg,
        run_dir,
        experiment,
        checkpoint=str(checkpoint) if checkpoint is not None else None,
        gate_predictor=str(gate_predictor) if gate_predictor is not None else None,
        episodes=episodes,
        workers=workers,
        methods=methods,
        video=video,
        resume=resume is not None,
    )
    typer.echo((run_dir / f"{experiment}.md").read_text().rstrip())
    typer.echo(f"wall time {out.wall_s:.1f} s; files: {', '.join(p.name for p in out.files)}")
    typer.echo(f"results in {run_dir}")


@app.command("leaderboard")
def leaderboard_cmd(
    levels: str | None = typer.Option(None, help="Levels to train and fly, e.g. 1,3 (default: 1,2,3,4)."),
    runs_hympc: int | None = typer.Option(None, help="hyMPC runs (search + distillation) per level (3)."),
    runs_ppo: int | None = typer.Option(None, help="PPO runs per level (5)."),
    runs_sac: int | None = typer.Option(None, help="SAC runs per level (3)."),
    budget: int | None = typer.Option(None, help="Algorithm-1 samples per search (3000)."),
    ppo_steps: int | None = typer.Option(None, help="PPO steps per run (1000000)."),
    sac_steps: int | None = typer.Option(None, help="SAC steps per run (500000)."),
    envs: int | None = typer.Option(None, help="Native vector envs of an SB3 run (64)."),
    eval_freq: int | None = typer.Option(
        None, help="SB3 runs: validation evaluation every N steps (100000)."
    ),
    eval_episodes: int | None = typer.Option(None, help="... of this many episodes (10)."),
    curve_points: int | None = typer.Option(
        None, help="Points of each hyMPC run's validation curve (6; 0: none)."
    ),
    val_episodes: int | None = typer.Option(
        None, help="Validation episodes per run, to choose the shipped run (20)."
    ),
    episodes: int | None = typer.Option(None, help="Evaluation episodes per level and method (100)."),
    train_episodes: int | None = typer.Option(None, help="Training-seed episodes per constant (20)."),
    gaussian_episodes: int | None = typer.Option(None, help="hyMPC-Gaussian episodes per level (20)."),
    fixed_board: list[Path] | None = typer.Option(
        None,
        help="A levels run that flew the fixed methods on the same seeds (repeatable): fly only the trained.",
    ),
    distilled: str | None = typer.Option(
        None, help="Distilled methods beside hympc-nn, from each hyMPC run's search (hympc-ens,hympc-ts)."
    ),
    extend: Path | None = typer.Option(
        None,
        help="Start --state from this finished leaderboard's state: its runs and flights kept, only "
        "what the options add (e.g. --distilled) trained and flown.",
    ),
    state: Path = typer.Option(
        Path("runs/levels_leaderboard.state"), help="The state file (restart: the same)."
    ),
    workers: int = typer.Option(2, help="Training jobs side by side (one run per worker)."),
    threads: int | None = typer.Option(None, help="Cores per job (default: the machine's cores / workers)."),
    eval_workers: int | None = typer.Option(
        None, help="Worker processes of the evaluations (default: the cores)."
    ),
    backend: str = typer.Option("local", help="local (processes) or ray (one job per Ray task)."),
    address: str | None = typer.Option(None, help="Ray cluster address (none: a local Ray instance)."),
    fresh: bool = typer.Option(False, help="Forget the state and start again."),
    status: bool = typer.Option(
        False,
        help="Print every step's folder, progress and wall time, and the runs per level and "
        "method; run nothing.",
    ),
    pack: Path | None = typer.Option(
        None,
        help="Copy the state and every step's run folder into this folder, to carry the "
        "leaderboard elsewhere (stop it first); run nothing (hympc_train/leaderboard_carry.py).",
    ),
    unpack: Path | None = typer.Option(
        None, help="Put a pack back into this folder (then run the same command to continue); run nothing."
    ),
    max_partial_mb: float = typer.Option(
        64.0, help="--pack: an unfinished step larger than this is left out and trained again."
    ),
    force: bool = typer.Option(False, help="--unpack: overwrite files here that differ from the pack's."),
) -> None:
    """The levels leaderboard end to end (SPEC section 11): every level's training runs, the
    validation flights that choose the runs to ship, the board over runs and levels. Run the
    same command again after a kill: it continues (hympc_train/leaderboard.py)."""

    from hympc_train.leaderboard import Leaderboard, load_plan

    if unpack is not None:
        from hympc_train.leaderboard_carry import unpack as unpack_files

        try:
            written = unpack_files(unpack, force=force)
        except (FileNotFoundError, FileExistsError) as exc:
            _fail(str(exc))
        typer.echo(f"unpacked {written} files from {unpack}; continue with: hympc-train leaderboard")
        return
    given = {
        "runs_hympc": runs_hympc,
        "runs_ppo": runs_ppo,
        "runs_sac": runs_sac,
        "budget": budget,
        "ppo_steps": ppo_steps,
        "sac_steps": sac_steps,
        "envs": envs,
        "eval_freq": eval_freq,
        "eval_episodes": eval_episodes,
        "curve_points": curve_points,
        "val_episodes": val_episodes,
        "episodes": episodes,
        "train_episodes": train_episodes,
        "gaussian_episodes": gaussian_episodes,
    }
    given = {k: v for k, v in given.items() if v is not None}
    if backend not in ("local", "ray"):
        _fail(f"--backend {backend!r}: choose local or ray")
    try:
        if levels is not None:
            given["levels"] = tuple(int(n) for n in levels.split(","))
        if fixed_board:
            given["fixed_boards"] = tuple(str(b) for b in fixed_board)
        if distilled is not None:
            given["distilled"] = tuple(m for m in distilled.split(",") if m)
        if pack is not None and not state.is_file():
            raise FileNotFoundError(f"--pack: no leaderboard state {state}")
        quiet = status or pack is not None
        if extend is not None and not quiet:
            from hympc_train.leaderboard import extend as extend_board

            plan = extend_board(extend, state, given)
            typer.echo(
                f"leaderboard {state}: extends {extend} ({', '.join(plan.distilled) or 'no new method'})"
            )
        else:
            plan = load_plan(state, given, fresh and not quiet, save=not quiet)
    except (ValueError, FileNotFoundError, FileExistsError) as exc:
        _fail(str(exc))
    cores = os.cpu_count() or 1
    board = Leaderboard(
        plan,
        state,
        workers=max(1, workers),
        threads=threads or max(1, cores // max(1, workers)),
        eval_workers=eval_workers or cores,
        backend=backend,
        address=address,
        echo=typer.echo,
    )
    if status:
        from hympc_train.leaderboard_status import (
            flights_left,
            method_markdown,
            status_markdown,
            training_left,
        )

        rows = board.status()
        pid = board.running()
        running = f"running (pid {pid})" if pid else f"not running (no live process in {board.pid_file})"
        typer.echo(f"leaderboard {state}: {running}\n")
        typer.echo(status_markdown(rows) + "\n\n" + method_markdown(rows, plan))
        typer.echo("\n" + training_left(rows, plan, board.workers) + "\n" + flights_left(rows, plan))
        return
    if pack is not None:
        from hympc_train.leaderboard_carry import pack as pack_files

        try:
            typer.echo(pack_files(board, pack, max_partial_mb).summary() + f" into {pack}")
        except (ValueError, RuntimeError, FileNotFoundError, FileExistsError) as exc:
            _fail(str(exc))
        return
    typer.echo(f"leaderboard state: {state} (plan: {state.name}.plan.json)")
    try:
        board.run()
    except RuntimeError as exc:
        _fail(str(exc), code=1)


@app.command()
def fly(
    episodes: int = typer.Option(1, help="Number of seeded episodes."),
    seed: int = typer.Option(0, help="Seed of the first episode."),
    predictor: str = typer.Option("oracle", help="Gate predictor: oracle, mlp or constant_velocity."),
    env_id: str = typer.Option("SwingingGate-v1", help="Environment id."),
    mpc_solver: str | None = typer.Option(None, help="MPC solver: ilqr (default), fatrop or ipopt."),
    lam: float = typer.Option(0.0, help="lambda (0 = pure passing)."),
    grid_step: float | None = typer.Option(None, help="t_p grid step in s (default: dt = 0.02)."),
    min_success: int | None = typer.Option(None, help="Exit 1 if fewer episodes succeed."),
    video: str | None = typer.Option(None, help="Also write the flights to this .gif or .mp4 file."),
) -> None:
    """Fly with lambda and the best t_p of the planning API; print traversal errors (the
    flight check of ``python -m hympc_env``, same options)."""
    from hympc_env.flight_check import PREDICTORS, SOLVERS, run_flight_check

    if predictor not in PREDICTORS:
        _fail(f"--predictor {predictor!r}: choose one of {', '.join(PREDICTORS)}")
    if mpc_solver is not None and mpc_solver not in SOLVERS:
        _fail(f"--mpc-solver {mpc_solver!r}: choose one of {', '.join(SOLVERS)}")
    if video is not None and Path(video).suffix.lower() not in (".gif", ".mp4"):
        _fail(f"--video {video}: use a .gif or .mp4 file name")
    if video is not None and Path(video).suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            _fail("--video .mp4 needs imageio and imageio-ffmpeg: pip install 'hympc[video]'")
    raise typer.Exit(
        run_flight_check(episodes, seed, predictor, env_id, mpc_solver, lam, grid_step, min_success, video)
    )


def main() -> None:
    """The ``hympc-train`` entry point: :data:`app`, with a shipped artefact whose bytes are
    not its manifest's (``hympc_env.pretrained.verify``) reported in one line, exit code 2."""
    from hympc_env.pretrained import TamperedArtifactError

    try:
        app(prog_name="hympc-train")
    except TamperedArtifactError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise SystemExit(2) from None
