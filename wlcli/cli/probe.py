"""`wl probe`: the probes of the nets (issue 21), each a measurement with a seed and a record."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.table import Table

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.paths import check_out_dir

probe_app = typer.Typer(help="Probes of the nets (issue 21, docs/neural.md).", no_args_is_help=True)
app.add_typer(probe_app, name="probe")


def _save(out: Path | None, name: str, record: dict) -> None:
    if out is None:
        return
    from wlcli.paths import safe_name, write_json_atomic

    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{safe_name(name)}.json"
    write_json_atomic(path, record)
    console.print(f"[dim]{path}[/]")


def _check_fit(samples: int, sweeps: int) -> None:
    """The supervised fits' sizes (capacity, switch): one WlError saying what is allowed."""
    from wlcli.errors import WlError

    if samples < 100 or sweeps < 1:
        raise WlError(f"--samples {samples} / --sweeps {sweeps}: allowed are at least 100 samples and 1 sweep")


def _score(row: dict) -> str:
    """A probe row's score with its 95% interval, as the tables print it."""
    return f"{row['score']:.2f} [{row['ci95'][0]:.2f}, {row['ci95'][1]:.2f}]"


@probe_app.command("agents")
def agents(
    method: str = options.METHOD,
    recipe: str = options.RECIPE,
    seed: int = options.SEED,
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    out: Path = options.path_option(None, "--out", help="Also write the record here (FOLDER/agents.json)."),
) -> None:
    """Each agent's greedy action against its goal's straight move, state by state."""
    check_out_dir(out, "--out")
    from dataclasses import asdict

    from wlcli.experiment.plan import resolve
    from wlcli.experiment.probes import agents_probe

    plan = resolve(method, recipe=recipe, seed=seed, scale=scale, sets=sets, world=world)
    rows = agents_probe(plan)
    table = Table(title=f"{plan.method.name}'s agents (seed {seed}): greedy action against the straight move")
    for col in ("agent", "goal's direction", "states", "straight", "within 45°"):
        table.add_column(col, justify="right")
    for r in rows:
        table.add_row(r.agent, r.case, str(r.states), str(r.straight), str(r.within_45))
    console.print(table)
    _save(
        out,
        "agents",
        {"method": plan.method.name, "seed": seed, "config": plan.to_dict(), "rows": [asdict(r) for r in rows]},
    )


@probe_app.command("capacity")
def capacity(
    recipe: str = typer.Option("q", "--recipe", help="The nets' settings: a recipe of q (default: q's own)."),
    seed: int = options.SEED,
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    samples: int = typer.Option(
        100_000, "--samples", help="Visited states the nets are fitted on (80%) and tested on."
    ),
    sweeps: int = typer.Option(20, "--sweeps", help="Passes of the supervised fit."),
    lr: float = typer.Option(
        None,
        "--lr",
        callback=options.in_range("--lr", 0.0, 10.0, low_open=True),
        help="The fit's SGD step (default: the recipe's net_lr).",
    ),
    out: Path = options.path_option(None, "--out", help="Also write the record here (FOLDER/capacity.json)."),
) -> None:
    """Can the paper's nets hold a lookup table's policy? Fit them to its values, score both."""
    check_out_dir(out, "--out")
    from wlcli.experiment.plan import resolve
    from wlcli.experiment.probes import capacity_probe

    _check_fit(samples, sweeps)
    plan = resolve(None, recipe=recipe, seed=seed, scale=scale, sets=sets, world=world)
    with console.status("learning the table, fitting the nets, scoring both"):
        record = capacity_probe(plan, samples, sweeps, lr)
    table = Table(title=f"capacity: {plan.learn.hidden}-unit nets fitted to q-table's values (seed {seed})")
    table.add_column("measure")
    table.add_column("value", justify="right")
    for name in ("table", "nets"):
        r = record[name]
        table.add_row(f"{name}: score [95% CI]", _score(r))
    table.add_row(
        "fit: rms error on held-out visited states", f"{record['fit_rmse']:.4f} (values' sd {record['value_sd']:.4f})"
    )
    table.add_row("fit: greedy action the table's", f"{record['greedy_agreement']:.1%}")
    console.print(table)
    _save(out, "capacity", {"seed": seed, "config": plan.to_dict(), **record})


@probe_app.command("switch")
def switch(
    recipe: str = typer.Option("hierarchical", "--recipe", help="Hierarchical Q-learning's recipe (default: its own)."),
    seed: int = options.SEED,
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    samples: int = typer.Option(100_000, "--samples", help="States the fixed switch visits: 80% fitted, 20% tested."),
    sweeps: int = typer.Option(20, "--sweeps", help="Passes of the imitation's supervised fit."),
    lr: float = typer.Option(
        None,
        "--lr",
        callback=options.in_range("--lr", 0.0, 10.0, low_open=True),
        help="The fit's SGD step (default: the recipe's net_lr).",
    ),
    out: Path = options.path_option(None, "--out", help="Also write the record here (FOLDER/switch.json)."),
) -> None:
    """Hierarchical's switch four ways over the same agents: learnt, fixed, imitating, imitation + learning."""
    check_out_dir(out, "--out")
    from wlcli.experiment.plan import resolve
    from wlcli.experiment.probes import switch_probe

    _check_fit(samples, sweeps)
    plan = resolve(None, recipe=recipe, seed=seed, scale=scale, sets=sets, world=world)
    with console.status("learning the agents and the switch, imitating the fixed switch, learning on, scoring"):
        record = switch_probe(plan, samples, sweeps, lr)
    table = Table(title=f"hierarchical's switch over the same agents (seed {seed})")
    table.add_column("switch")
    table.add_column("score [95% CI]", justify="right")
    for r in record["rows"]:
        table.add_row(r["switch"], _score(r))
    console.print(table)
    console.print(f"imitation: greedy agent the fixed switch's on {record['agreement']:.1%} of held-out visited states")
    _save(out, "switch", {"seed": seed, "config": plan.to_dict(), **record})


@probe_app.command("q-phase")
def q_phase(
    methods: str = typer.Option(
        "agent-hierarchy,wq,w-learning,negotiated,collective-happiness",
        "--methods",
        help="Methods built on the agents, comma-separated, each with its own recipe and found strengths.",
    ),
    seeds: str = typer.Option("1,2,3", "--seeds", help="Learning seeds, e.g. 1,2,3 or 1-5."),
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    out: Path = options.path_option(None, "--out", help="Also write the tables here (FOLDER/q_phase*.{csv,md,json})."),
) -> None:
    """What the Q phase (length, rate, starting noise) does to the agents and every method on them."""
    check_out_dir(out, "--out")
    import pandas as pd

    from wlcli.cli.options import parse_seeds
    from wlcli.cli.progress import job_progress
    from wlcli.experiment.probes import Q_PHASE_VARIANTS, q_phase_probe, q_phase_summary
    from wlcli.results.store import write_text_atomic
    from wlcli.selection.registry import METHODS

    names = options.parse_methods(methods, METHODS)
    seed_list = parse_seeds(seeds)
    with job_progress() as progress:
        task = progress.add_task("q-phase probe", total=len(names) * len(seed_list) * len(Q_PHASE_VARIANTS), info="")
        record = q_phase_probe(names, seed_list, scale, sets, world=world, tick=lambda: progress.advance(task))
    if out is not None:  # the scores first: nothing learnt is lost if a table below fails
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out / "q_phase_scores.csv", pd.DataFrame(record["scores"]).to_csv(index=False))
        write_text_atomic(out / "q_phase_agents.csv", pd.DataFrame(record["agents"]).to_csv(index=False))
    rows = q_phase_summary(record)
    md = q_phase_markdown(rows, seed_list, world or "default", record["protocol"])
    table = Table(title=f"the Q phase's settings (seeds {seeds}, each from the method's recipe)")
    for col in ("method", "Q phase", "mean score", "minus the recipe's", "higher in", "A_f straight through a wall"):
        table.add_column(col, justify="right")
    for r in rows:
        table.add_row(*_q_phase_cells(r))
    console.print(table)
    if out is not None:
        write_text_atomic(out / "q_phase.md", md)
        write_text_atomic(
            out / "q_phase.json",
            json.dumps({"world": world or "default", "scale": scale, "sets": sets, **record}, indent=2),
        )
        console.print(f"[dim]{out}/q_phase.md, q_phase_scores.csv, q_phase_agents.csv, q_phase.json[/]")


def _q_phase_cells(r: dict) -> list[str]:
    """One summary row as the printed table and the Markdown file show it."""
    return [
        r["method"],
        r["variant"],
        f"{r['mean']:.2f}",
        f"{r['diff']:+.2f} [{r['diff_low']:+.2f}, {r['diff_high']:+.2f}]",
        f"{r['higher']} of {r['seeds']}",
        f"{r['fire_wall_straight']} of {r['fire_wall_states']}",
    ]


def q_phase_markdown(rows: list[dict], seeds: list[int], world: str, protocol: dict) -> str:
    """The q-phase probe's summary as a Markdown table."""
    lines = [
        f"# The Q phase's settings, world {world}, seeds {', '.join(map(str, seeds))}",
        "",
        "Each method learnt with its own recipe, one Q-phase setting changed, and scored on "
        f"{protocol['repeats']} repetitions of {protocol['steps']} steps over {protocol['houses']} houses;",
        "a variant meets the same houses as the recipe's Q phase at the same seed, so the difference is",
        "paired. Made by `wl probe q-phase` (docs/neural.md).",
        "",
        "| method | Q phase | mean score | minus the recipe's [95% CI over seeds] | higher in "
        "| A_f straight toward smoke through a wall |",
        "| --- | --- | ---: | ---: | ---: | ---: |",
    ]
    lines += ["| " + " | ".join(_q_phase_cells(r)) + " |" for r in rows]
    return "\n".join(lines) + "\n"


@probe_app.command("opportunism")
def opportunism(
    method: str = options.METHOD,
    recipe: str = options.RECIPE,
    seed: int = options.SEED,
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    houses: int = typer.Option(10, "--houses", help="Houses watched."),
    steps: int = typer.Option(2000, "--steps", help="Steps in each house."),
    margin: float = typer.Option(
        0.1,
        "--margin",
        callback=options.in_range("--margin", 0.0, 1.0),
        help="Within this share of an agent's Q range of its best.",
    ),
    out: Path = options.path_option(None, "--out", help="Also write the record here (FOLDER/opportunism-METHOD.json)."),
) -> None:
    """How often the executed action also serves an agent other than the one obeyed (issue 24)."""
    check_out_dir(out, "--out")
    from wlcli.errors import WlError
    from wlcli.experiment.plan import resolve
    from wlcli.experiment.probes import opportunism_probe

    if houses < 1 or steps < 1 or not 0.0 <= margin <= 1.0:
        raise WlError(f"--houses {houses} / --steps {steps} / --margin {margin}: allowed are 1 or more, and 0 to 1")
    plan = resolve(method, recipe=recipe, seed=seed, scale=scale, sets=sets, world=world)
    with console.status(f"learning {plan.method.name} and the reference agents, watching {houses} houses"):
        record = opportunism_probe(plan, houses, steps, margin)
    switches = record["goal_switches_per_100"]
    console.print(
        f"{plan.method.name}: the action serves another agent on {record['opportune_share']:.1%} of steps; "
        + ("no agent obeyed" if switches is None else f"{switches:.1f} goal switches per 100 steps"),
        highlight=False,
    )
    _save(out, f"opportunism-{plan.method.name}", {"seed": seed, "config": plan.to_dict(), **record})


@probe_app.command("ecosystem")
def ecosystem(
    method: str = options.METHOD,
    recipe: str = options.RECIPE,
    seed: int = options.SEED,
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    weights: str = typer.Option(
        None, "--weights", help="The strengths r_i (d=0.87,p=0.01,...); default: the recipe's."
    ),
    newcomer: str = typer.Option(
        "all", "--newcomer", help="The agent that arrives and leaves (d, p, c, w, u, s, m, f), or all."
    ),
    houses: int = typer.Option(200, "--houses", help="Houses run."),
    steps: int = typer.Option(1500, "--steps", help="Steps in each house."),
    window: int = typer.Option(50, "--window", help="Steps per point of the score's curve."),
    out: Path = options.path_option(None, "--out", help="Also write the record here (FOLDER/ecosystem-METHOD.json)."),
) -> None:
    """Agents arriving and leaving while the animat runs, nothing re-learnt (issue 24, experiment 4).

    The collection is learnt once; in each house the newcomer arrives at a third of the steps and
    leaves at two thirds. Prints the score's response and the residents' bids in the states the
    newcomer contests (docs/further.md)."""
    check_out_dir(out, "--out")
    from wlcli.agents.collection import AGENT_KEYS
    from wlcli.errors import WlError
    from wlcli.experiment.collection import learn
    from wlcli.experiment.ecosystem import METHODS, check_schedule, run_ecosystem
    from wlcli.experiment.plan import resolve

    check_schedule(houses, steps, window)  # before the learning
    if method not in METHODS:
        raise WlError(f"--method {method}: the ecosystem probe runs {' or '.join(METHODS)} (no W table to re-learn)")
    if newcomer == "all":
        chosen = list(range(len(AGENT_KEYS)))
    elif newcomer in AGENT_KEYS:
        chosen = [AGENT_KEYS.index(newcomer)]
    else:
        raise WlError(f"--newcomer {newcomer!r}: allowed are {', '.join(AGENT_KEYS)} or all")
    plan = resolve(method, weights=weights, recipe=recipe, seed=seed, scale=scale, sets=sets, world=world)
    with console.status(f"learning {plan.method.name}, then {len(chosen)} newcomer(s) x {houses} houses"):
        learnt = learn(plan.method, plan.weights, plan.world, plan.learn, plan.seed)
        records = [
            run_ecosystem(method, learnt.q[0], plan.world, seed, n, houses, steps, window=window) for n in chosen
        ]
    table = Table(title=f"{method}: a newcomer for steps {records[0]['arrive']}-{records[0]['leave']} of {steps}")
    for col in (
        "newcomer",
        "arrival effect",
        "departure effect",
        "wins contested",
        "residents' bid without -> with",
        "rose / fell",
    ):
        table.add_column(col, justify="right")
    for r in records:
        table.add_row(
            r["newcomer"],
            f"{r['arrival_effect']:+.2f}",
            f"{r['departure_effect']:+.2f}",
            f"{r['newcomer_wins_contested']:.1%}",
            f"{r['residents_bid_without']:.4f} -> {r['residents_bid_with']:.4f}",
            f"{r['bid_rose_share']:.1%} / {r['bid_fell_share']:.1%}",
        )
    console.print(table)
    _save(out, f"ecosystem-{method}", {"seed": seed, "config": plan.to_dict(), "newcomers": records})


@probe_app.command("crowd")
def crowd(
    method: str = typer.Option("w-learning", "--method", help="w-learning or negotiated."),
    size: int = typer.Option(16, "--size", help="Agents in the crowd, all after putting out fire."),
    seed: int = options.SEED,
    world: str = options.WORLD,
    out: Path = options.path_option(None, "--out", help="Also write the record here (FOLDER/crowd-METHOD-SIZE.json)."),
) -> None:
    """A crowd after one goal (putting out fire) against one Q-learner on it, and the crowd with a
    random quarter removed (issue 24, experiment 3; docs/further.md)."""
    check_out_dir(out, "--out")
    import numpy as np

    from wlcli.experiment import crowd as C
    from wlcli.experiment.plan import resolve
    from wlcli.learning import Protocol, child, root

    if method not in C.METHODS:
        from wlcli.errors import WlError

        raise WlError(f"--method {method}: a crowd is arbitrated by {' or '.join(C.METHODS)}")
    C.crowd_spec(size, np.random.default_rng(0))  # the size's own check
    plan = resolve("w-learning", seed=seed, scale="paper", world=world)
    seq = root(seed)
    g = np.random.default_rng(child(seq, 60, size))
    spec = C.crowd_spec(size, g)
    present = np.ones(size, bool)
    present[g.choice(size, size=size // 4, replace=False)] = False
    held_out = child(seq, 62)
    with console.status(f"learning a crowd of {size} and one Q-learner, scoring both"):
        single = C.single_spec()
        one = C.evaluate_crowd(
            "negotiated", single, C.learn_crowd("negotiated", single, plan.world, plan.learn, child(seq, 61)),
            plan.world, Protocol(), seed=held_out,
        )  # fmt: skip
        learnt = C.learn_crowd(method, spec, plan.world, plan.learn, child(seq, 61))
        full = C.evaluate_crowd(method, spec, learnt, plan.world, Protocol(), seed=held_out)
        part = C.evaluate_crowd(method, spec, learnt, plan.world, Protocol(), seed=held_out, present=present)
    table = Table(title=f"{method}, {size} agents, seed {seed}: the goal's score (fire points per 100 steps)")
    for col in ("who", "goal's score", "global score", "unexpressed (< 1% of steps)"):
        table.add_column(col, justify="right")
    for who, ev, mask in (("one Q-learner (A_f)", one, None), ("the crowd", full, None),
                          ("a quarter removed", part, present)):  # fmt: skip
        share = ev["win_share"] if mask is None else ev["win_share"][mask]
        goal, score = f"{ev['fire_score'].mean():.2f}", f"{ev['score'].mean():.2f}"
        table.add_row(who, goal, score, f"{(share < 0.01).mean():.0%}")
    console.print(table)
    evaluations = (("single", one), ("crowd", full), ("reduced", part))
    record = {
        "seed": seed, "method": method, "size": size, "kinds": [spec.kind(j) for j in range(size)],
        "strengths": spec.r.tolist(), "removed": np.flatnonzero(~present).tolist(),
        **{f"{who}_{key}": np.asarray(ev[key]).tolist() for who, ev in evaluations
           for key in ("score", "fire_score", "win_share")},
    }  # fmt: skip
    _save(out, f"crowd-{method}-{size}", record)
