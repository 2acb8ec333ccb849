"""`wl peer`: a well-kept library's learner trained on wl/HouseRobot-v0 and scored by our protocol
(issue 21: Stable-Baselines3's DQN beside our `q`, with the same experience and gamma)."""

from __future__ import annotations

from pathlib import Path

import typer

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.errors import WlError
from wlcli.paths import check_out_dir

ALGOS = ("dqn",)


@app.command()
def peer(
    algo: str = typer.Option("dqn", "--algo", help="The library learner: dqn (Stable-Baselines3)."),
    seeds: str = typer.Option("1", "--seeds", help="Seeds, e.g. 1 or 1-3 or 1,4: one learning each."),
    world: str = options.WORLD,
    budget: int = typer.Option(140_000, "--budget", help="Interactions (q's 100 trials x 1,400 steps)."),
    repeats: int = typer.Option(20, "--repeats", help="Held-out protocol repetitions (20,000 steps, 30 houses each)."),
    steps: int = typer.Option(None, "--steps", help="Steps per repetition (default the protocol's 20,000)."),
    houses: int = typer.Option(None, "--houses", help="Houses per repetition (default 30)."),
    out: Path = options.path_option(
        Path("results/peers"), "--out", help="Records go to OUT/sb3-ALGO/seed-K/result.json."
    ),
) -> None:
    """Train the peer for --budget interactions at each seed and score it on the houses
    `wl evaluate --seed K` gives every method; one record per seed."""
    from wlcli.learning import Protocol
    from wlcli.recipe import load_world
    from wlcli.results.store import save_result

    if algo not in ALGOS:
        raise WlError(f"--algo {algo!r}: allowed are {', '.join(ALGOS)}")
    from wlcli.cli.options import parse_seeds
    from wlcli.peers import sb3

    chosen = parse_seeds(seeds)
    check_out_dir(out, "--out")
    loaded = load_world(world)
    if budget < 1:
        raise WlError(f"--budget {budget} is out of range: allowed is at least 1 interaction")
    if repeats < 1:
        raise WlError(f"--repeats {repeats} is out of range: allowed is at least 1")
    base = Protocol(repeats=repeats)
    try:
        protocol = Protocol(steps=steps or base.steps, houses=houses or base.houses, repeats=repeats)
    except Exception as err:  # ConfigError: steps below houses
        raise WlError(str(err)) from None
    sb3._sb3()  # a missing library is one line before any learning
    for k in chosen:
        summary, config = sb3.run_peer(loaded.name, loaded.config, budget, k, protocol)
        folder = out / f"{sb3.NAME}" / f"seed-{k}"
        save_result(folder, "peer", summary, config)
        lo, hi = summary["ci95"]
        console.print(
            f"{sb3.NAME} seed {k}: {summary['score_per_100']:.3f} [{lo:.2f}, {hi:.2f}] per 100 steps "
            f"({budget:,} interactions, trained in {summary['train_s']:.0f} s) -> {folder}",
            highlight=False,
        )
