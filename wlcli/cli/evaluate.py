"""`wl evaluate`: score a collection by the paper's protocol, K times on independent houses."""

from __future__ import annotations

import json
import time
from pathlib import Path

import typer
from rich.table import Table

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.errors import WlError
from wlcli.paths import check_out_dir


@app.command()
def evaluate(
    method: str = options.METHOD,
    run: Path = options.path_option(None, "--run", help="A run folder from `wl train` (else it trains first)."),
    weights: str = options.WEIGHTS,
    recipe: str = options.RECIPE,
    steps: int = typer.Option(None, "--steps", help="Steps per repetition (paper: 20000)."),
    houses: int = typer.Option(None, "--houses", help="Houses per repetition (paper: 30)."),
    repeats: int = typer.Option(None, "--repeats", help="K protocol repetitions on independent houses (default 5)."),
    old_seeds: str = typer.Option(None, "--seeds", hidden=True, help="The old spelling of --repeats: refused."),
    seed: int = options.SEED,
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    device: str = options.DEVICE,
    defaults: bool = options.DEFAULTS,
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
    out_dir: Path = options.path_option(None, "--out", help="Also save the result record here (for `wl compare`)."),
    problem: str = options.PROBLEM,
    episodes: int = typer.Option(None, "--episodes", help="With --problem: held-out episodes (default 50)."),
) -> None:
    """Score per 100 steps with a 95% bootstrap interval, memory, updates, win shares.

    With --problem ant (or a problem file): the mean return per held-out episode with its interval."""
    if old_seeds is not None:
        raise WlError(
            f"--seeds {old_seeds}: wl evaluate learns once (--seed); its protocol repetitions are --repeats K "
            "(--seeds names learning seeds, in wl curve, peer, probe and problem)"
        )
    check_out_dir(out_dir, "--out")
    if problem not in (None, "house"):
        from wlcli.cli.problem import evaluate_problem, refuse_house_options
        from wlcli.problems.registry import resolve

        found = resolve(problem)
        refuse_house_options(
            problem, run=run, weights=weights, recipe=recipe, houses=houses, repeats=repeats, set=sets, world=world,
            device=device, defaults=defaults, scale=None if scale == "paper" else scale,
        )  # fmt: skip
        evaluate_problem(found, method, seed, episodes, steps, json_out, out_dir)
        return
    if episodes is not None:
        raise WlError("--episodes: an option of --problem; the house robot's protocol takes --steps and --houses")
    import numpy as np

    from wlcli.config import WorldConfig
    from wlcli.experiment.collection import learn
    from wlcli.experiment.pipeline import score_plan
    from wlcli.experiment.plan import describe, resolve
    from wlcli.results.store import load_run, save_result

    start = time.perf_counter()
    if run is not None:
        if world is not None:
            raise WlError(f"--world {world}: a run is scored in the world it learnt in; give no --world with --run")
        learnt, saved = load_run(run)
        if method and method != saved["method"]:
            raise WlError(f"--method {method} contradicts the run's method {saved['method']}")
        plan = resolve(
            saved["method"],
            seed=seed,
            scale=scale,
            steps=steps,
            houses=houses,
            repeats=repeats,
            sets=sets,
            device=device,
        )
        plan.world = WorldConfig.from_dict(saved["world"], f"{run}/config.json world")
        plan.world_name = saved.get("world_name", "default")
        plan.weights = np.asarray(saved["weights"])
    else:
        plan = resolve(
            method,
            weights=weights,
            recipe=recipe,
            seed=seed,
            scale=scale,
            steps=steps,
            houses=houses,
            repeats=repeats,
            sets=sets,
            device=device,
            world=world,
            defaults=defaults,
        )
        if not json_out:
            _sources(plan)
        with console.status(f"learning {plan.method.name} ({describe(plan)})"):
            learnt = learn(plan.method, plan.weights, plan.world, plan.learn, plan.seed)
    with console.status(f"scoring {plan.method.name}: {plan.protocol.repeats} x {plan.protocol.steps} steps"):
        out = score_plan(plan, learnt)
    out["wall_s"] = time.perf_counter() - start
    if out_dir is not None:
        save_result(out_dir, "evaluate", out, plan.to_dict())
    if json_out:
        typer.echo(json.dumps(out))
        return
    _print(out)


def breakdown_table(out: dict) -> Table:
    """Where the score comes from: events and points per 100 steps for each reward term."""
    table = Table(title="where the points come from (per 100 steps)")
    table.add_column("reward term")
    table.add_column("events", justify="right")
    table.add_column("points", justify="right")
    for term, v in out["breakdown"].items():
        table.add_row(term.replace("_", " "), f"{v['events_per_100']:.2f}", f"{v['points_per_100']:+.2f}")
    total = sum(v["points_per_100"] for v in out["breakdown"].values())
    table.add_row("[bold]score[/]", "", f"[bold]{total:+.2f}[/]")
    table.add_row("stuck: a chosen move left it in place", f"{out['stuck_rate']:.1%}", "")
    table.add_row("stay: it chose to stay", f"{out['stay_rate']:.1%}", "")
    table.caption = f"world {out.get('config', {}).get('world_name', '?')}"
    return table


def _print(out: dict) -> None:
    table = Table(title=f"{out['method']}: {out['repeats']} x {out['steps']} steps over {out['houses']} houses")
    table.add_column("measure")
    table.add_column("ours", justify="right")
    table.add_column("paper", justify="right")
    paper = out["paper"]
    low, high = out["ci95"]
    score_paper = "-" if paper["score"] is None else f"{paper['score']:.3f}"
    table.add_row("score per 100 steps", f"{out['score_per_100']:.3f} [{low:.3f}, {high:.3f}]", score_paper)
    table.add_row("memory (values)", str(out["memory"]), str(paper["memory"] or "-"))
    table.add_row("updates/step learning", f"{out['updates_learning']:.2f}", paper["updates_learning"])
    table.add_row("updates/step exploiting", f"{out['updates_exploiting']:.2f}", paper["updates_exploiting"])
    table.add_row("leader switch rate", f"{out['leader_switch_rate']:.3f}", "-")
    shares = ", ".join(f"{k} {v:.0%}" for k, v in out["win_share"].items() if v > 0)
    table.add_row("win share", shares or "-", "-")
    if "competition_length" in out:
        table.add_row("competition length (mean)", f"{out['competition_length_mean']:.2f}", "2.3")
    console.print(table)
    console.print(breakdown_table(out))
    console.print(f"[dim]seed {out['seed']}, scale {out['scale']}, {out['wall_s']:.1f} s[/]")


def _sources(plan) -> None:
    """One line each: where the strengths and the learning settings of a resolved plan come from."""
    from rich.markup import escape

    if plan.method.searched:
        console.print(f"[dim]strengths: {escape(plan.weights_from)}[/]", highlight=False, soft_wrap=True)
    if plan.method.uses_q or plan.method.full_space:
        console.print(f"[dim]learning settings: {escape(plan.learn_from)}[/]", highlight=False, soft_wrap=True)
