"""`wl watch`: the house in the terminal, step by step, with the Figure-1 status line."""

from __future__ import annotations

import time
from pathlib import Path

import typer
from rich.live import Live
from rich.text import Text

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.errors import WlError


def legend() -> str:
    """What the map's characters mean."""
    from wlcli.world import render as R

    return (
        f"{R.WALL} wall  {R.DOOR} door  {R.PLUG} plug  {R.DIRT} dirt  {R.FIRE} fire  {R.ANIMAT} animat  "
        f"{R.FAMILY}/{R.STRANGER} family/stranger (identified)  {R.UNKNOWN_HUMAN} human not yet identified"
    )


SHORT = {
    "family_in_the_way": "family",
    "dirt": "dirt",
    "fire_put_out": "fire out",
    "plug": "plug",
    "stranger_unseen": "stranger unseen",
    "fire_exists": "fire",
    "fire_large": "large fire",
    "burnt_down": "burnt down",
}


def breakdown_line(b: dict) -> str:
    """The running breakdown in one line: points per 100 steps by term, and the stuck rate."""
    parts = [f"{SHORT[k]} {v['points_per_100']:+.1f}" for k, v in b["breakdown"].items()]
    return "points/100: " + "  ".join(parts) + f"   stuck {b['stuck_rate']:.0%}"


@app.command()
def watch(
    method: str = options.METHOD,
    run: Path = options.path_option(None, "--run", help="A run folder from `wl train` or an evolve run's best/."),
    weights: str = options.WEIGHTS,
    recipe: str = options.RECIPE,
    seed: int = options.SEED,
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world_opt: str = options.WORLD,
    fps: float = typer.Option(
        8.0, "--fps", callback=options.in_range("--fps", 0.0, 1000.0), help="Frames per second (0: as fast as it runs)."
    ),
    steps: int = typer.Option(400, "--steps", min=1, help="Steps to show."),
    problem: str = options.PROBLEM,
) -> None:
    """Animate a collection in one house: the map, then step, state, winning agent, action, next state.

    With --problem ant (or a problem file): the learnt method acting in one held-out episode."""
    if problem not in (None, "house"):
        from wlcli.cli.problem import refuse_house_options, watch_problem
        from wlcli.problems.registry import resolve

        found = resolve(problem)
        refuse_house_options(
            problem, run=run, weights=weights, recipe=recipe, set=sets, world=world_opt,
            scale=None if scale == "paper" else scale,
        )  # fmt: skip
        if fps < 0:
            raise WlError(f"--fps {fps}: allowed is 0 or more")
        watch_problem(found, method, seed, steps, fps)
        return
    import numpy as np

    from wlcli.config import WorldConfig
    from wlcli.experiment.collection import learn
    from wlcli.experiment.plan import describe, resolve
    from wlcli.experiment.stepper import Stepper
    from wlcli.results.store import load_run
    from wlcli.selection.registry import get_method
    from wlcli.world.engine import N_EVENTS, breakdown
    from wlcli.world.render import render_ansi, status_line

    if fps < 0:
        raise WlError(f"--fps {fps}: allowed is 0 or more")
    if run is not None:
        if world_opt is not None:
            raise WlError(
                f"--world {world_opt}: a run is watched in the world it learnt in; give no --world with --run"
            )
        learnt, saved = load_run(run)
        if method and method != saved["method"]:
            raise WlError(f"--method {method} contradicts the run's method {saved['method']}")
        m, world = get_method(saved["method"]), WorldConfig.from_dict(saved["world"], f"{run}/config.json world")
    else:
        plan = resolve(method, weights=weights, recipe=recipe, seed=seed, scale=scale, sets=sets, world=world_opt)
        m, world = plan.method, plan.world
        with console.status(f"learning {m.name} ({describe(plan)})"):
            learnt = learn(m, plan.weights, world, plan.learn, plan.seed)
    stepper = Stepper(m, learnt, world, seed)
    total = 0.0
    counts = np.zeros(N_EVENTS, np.int64)
    with Live(console=console, auto_refresh=False, transient=False) as live:
        for _ in range(steps):
            t = stepper.step()
            total += t.reward
            counts += t.events
            frame = render_ansi(
                stepper.batch.snapshot(0), status_line(t.step, t.state, t.action, t.next_state, t.winner)
            )
            extra = f"\nscore so far {100 * total / (t.step + 1):.2f} per 100 steps"
            extra += "\n" + breakdown_line(breakdown(counts, t.step + 1, world.reward, world.burn_after > 0))
            if t.rounds is not None:
                extra += f"   competition length {t.rounds}"
            live.update(Text(f"{m.title}\n{frame}{extra}\n{legend()}\n"), refresh=True)
            if fps > 0:
                time.sleep(1.0 / fps)
    console.print(f"[dim]{m.name}: {steps} steps, {100 * total / steps:.2f} per 100 steps, seed {seed}[/]")


__all__ = ["watch"]
