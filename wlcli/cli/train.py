"""`wl train`: learn a collection and save it to a run folder."""

from __future__ import annotations

import time
from datetime import datetime
from pathlib import Path

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.errors import WlError
from wlcli.paths import check_out_dir


@app.command()
def train(
    method: str = options.METHOD,
    weights: str = options.WEIGHTS,
    recipe: str = options.RECIPE,
    seed: int = options.SEED,
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    device: str = options.DEVICE,
    defaults: bool = options.DEFAULTS,
    out: Path = options.path_option(None, "--out", help="Run folder to create (default runs/<method>-<time>)."),
) -> None:
    """Learn a collection's Q (and W) tables; save them with their config and seed."""
    from wlcli.experiment import collection
    from wlcli.experiment.collection import learn
    from wlcli.experiment.plan import describe, resolve
    from wlcli.results.store import save_run

    plan = resolve(
        method,
        weights=weights,
        recipe=recipe,
        seed=seed,
        scale=scale,
        sets=sets,
        device=device,
        world=world,
        defaults=defaults,
    )
    from wlcli.cli.evaluate import _sources

    _sources(plan)
    folder = out or Path("runs") / f"{plan.method.name}-{datetime.now():%Y%m%d-%H%M%S}"
    if folder.exists():  # checked before the learning, not after it
        raise WlError(f"--out {folder}: already exists; a run folder is never overwritten, choose another")
    check_out_dir(folder.parent, "--out")
    start = time.perf_counter()
    with console.status(f"learning {plan.method.name} ({describe(plan)})"):
        learnt = learn(plan.method, plan.weights, plan.world, plan.learn, plan.seed)
    wall = time.perf_counter() - start
    save_run(folder, learnt, {**plan.to_dict(), "wall_s": wall})
    memory = collection.memory(plan.method, learnt)
    console.print(f"saved [bold]{folder}[/] ({plan.method.name}, memory {memory} values, {wall:.1f} s)")
