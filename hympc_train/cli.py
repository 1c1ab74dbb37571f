"""The ``hympc-train`` command line (typer)."""

from __future__ import annotations

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True, help="hyMPC training and evaluation.")


@app.callback()
def _root() -> None:
    """hyMPC training and evaluation on the SwingingGate environments."""


@app.command()
def fly(
    episodes: int = typer.Option(1, help="Number of seeded episodes."),
    seed: int = typer.Option(0, help="Seed of the first episode."),
    predictor: str = typer.Option("oracle", help="Gate predictor: oracle, mlp, constant_velocity."),
    env_id: str = typer.Option("SwingingGate-v0", help="Environment id."),
    grid_step: float = typer.Option(0.02, help="t_p grid step (s)."),
) -> None:
    """Fly with lambda = 0 and the best t_p of the planning API; print traversal errors."""
    from hympc_env.flight_check import main

    code = main(
        [
            f"--episodes={episodes}",
            f"--seed={seed}",
            f"--predictor={predictor}",
            f"--env-id={env_id}",
            f"--grid-step={grid_step}",
        ]
    )
    raise typer.Exit(code)
