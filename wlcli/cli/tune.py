"""`wl tune`: search a method's learning settings with a fixed budget; resumable (docs/tune.md)."""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from wlcli.cli import options
from wlcli.cli.app import app
from wlcli.cli.console import console
from wlcli.errors import WlError
from wlcli.paths import check_out_dir


@app.command()
def tune(
    method: str = options.METHOD,
    recipe: str = options.RECIPE,
    weights: str = options.WEIGHTS,
    budget: int = typer.Option(
        None, "--budget", help="Trials, the starting settings included (default: the recipe's [tune], else 30)."
    ),
    repeats: int = typer.Option(
        None, "--repeats", help="Search-house repetitions per trial (default: the recipe's, else 3)."
    ),
    held_out: int = typer.Option(None, "--held-out", help="Held-out repetitions for before and after (default 20)."),
    learnings: int = typer.Option(
        None,
        "--learnings",
        help="Independent learnings per trial, their scores averaged (default: the recipe's, else 1).",
    ),
    strengths: str = typer.Option(
        None,
        "--strengths-from",
        help="Fix the strengths to a saved result's (a `wl evolve --out` folder); default: the recipe's "
        "[tune] strengths_from, else its [weights].",
    ),
    settings: str = typer.Option(
        None, "--settings", help="Only these settings, comma-separated (default: the method's space)."
    ),
    seed: int = options.SEED,
    scale: str = options.SCALE,
    sets: list[str] = options.SET,
    world: str = options.WORLD,
    out: Path = options.path_option(
        None,
        "--out",
        help="Folder of the study and its tables (default results/tune/METHOD, or runs/SCALE/tune/METHOD).",
    ),
    json_out: bool = typer.Option(False, "--json", help="Print the record as one JSON object."),
    apply: bool = typer.Option(
        False, "--apply", help="Write the pick into the recipe's [learn] (the recipe given, or the method's own)."
    ),
) -> None:
    """Tune a method's own learning settings (never the world's); the same budget for every method."""
    from wlcli.experiment import tune as core
    from wlcli.experiment.plan import method_recipe, resolve
    from wlcli.results.store import provenance

    if recipe is None and method is not None and weights is None:
        own = method_recipe(method)  # the method's own recipe: its strengths, learning and budget
        recipe = own.path if own is not None else None
    plan = resolve(method, weights=weights, recipe=recipe, seed=seed, scale=scale, sets=sets, world=world)
    cfg = _config(plan, budget, repeats, held_out, learnings)
    if apply and (plan.recipe is None or plan.recipe.path is None):
        raise WlError("--apply: no recipe to write into; give --recipe")
    if apply and plan.scale != "paper":
        raise WlError("--apply: only a tune at --scale paper sets a recipe's [learn]")
    source = strengths or (plan.recipe.tune.get("strengths_from") if plan.recipe is not None else None)
    if source is not None:
        if weights is not None:
            raise WlError("--weights and --strengths-from: give one")
        from wlcli.recipe import recipes_dir

        plan.weights, source = core.strengths_from(str(source), plan.method.name, (recipes_dir().parent,))
    names = [n.strip() for n in settings.split(",") if n.strip()] if settings else None
    if names is None and plan.recipe is not None:
        names = list(plan.recipe.tune.get("settings", [])) or None
    core.restrict(core.space_for(plan.method), names, plan.method.name)  # refuse a bad name before any work
    folder = out or options.side_default(None, Path("results/tune"), plan.scale) / plan.method.name
    check_out_dir(folder, "--out")
    fingerprint = {
        "method": plan.method.name,
        "seed": plan.seed,
        "scale": plan.scale,
        "repeats": cfg.repeats,
        "startup": cfg.startup,
        **({"learnings": cfg.learnings} if cfg.learnings > 1 else {}),  # absent at 1: older studies resume
        "settings": names or [],
        **json.loads(json.dumps(plan.to_dict())),  # as JSON gives it back, so a resumed study compares equal
    }
    fingerprint.pop("sets", None)
    study = core.open_study(folder / "study.journal", fingerprint)
    done = len(core.finished(study))
    if done and not json_out:
        console.print(f"[dim]resuming {folder}: {min(done, cfg.trials)} of {cfg.trials} trials finished[/]")
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    best = [None]

    with Progress(*columns, console=console, transient=True, disable=json_out) as bar:
        task = bar.add_task(f"tuning {plan.method.name}", total=cfg.trials, completed=min(done, cfg.trials))

        def progress(result, total):
            if result.value is not None and (best[0] is None or result.value > best[0]):
                best[0] = result.value
            shown = "-" if best[0] is None else f"{best[0]:.2f}"
            bar.update(task, advance=1, description=f"tuning {plan.method.name} (best {shown})")

        record = core.tune_method(plan, cfg, names, study, progress)
    record.update(
        {
            "strengths_from": source,
            "seed": plan.seed,
            "scale": plan.scale,
            "world_name": plan.world_name,
            "config": plan.to_dict(),
            "provenance": provenance(),
        }
    )
    _save(folder, record, core.trial_rows(record))
    if apply:
        _apply(plan, record, folder)
    if json_out:
        typer.echo(json.dumps(record))
        return
    _print(record, folder)


def _apply(plan, record: dict, folder: Path) -> None:
    """Rewrite the recipe's [learn] with the pick (its other [learn] keys kept), atomically."""
    import os
    import tempfile

    from wlcli.experiment import tune as core

    path = Path(plan.recipe.path)
    learn = {**plan.recipe.learn, **record["chosen"]}
    b, a = record["before"], record["after"]
    comment = (
        f"Tuned by `wl tune --recipe {plan.method.name} --apply` in world {record['world_name']} (docs/tune.md; "
        f"trials in {folder}):\n{record['budget']['trials']} trials x {record['budget']['repeats']} repetitions"
        f"{_learnings(record)}; "
        f"held out on {record['budget']['held_out']} repetitions, "
        f"before {b['score_per_100']:.2f} -> after {a['score_per_100']:.2f}."
    )
    text = core.recipe_with_learn(path.read_text(), learn, comment)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    from wlcli.recipe import load_recipe

    try:
        load_recipe(tmp)  # the new recipe must load before it replaces the old one
    except WlError:
        os.unlink(tmp)
        raise
    os.replace(tmp, path)
    console.print(f"[dim]wrote the pick into {path} [learn][/]")


def _learnings(record: dict) -> str:
    """ ", each the mean of K learnings" where a tune learnt more than one collection a trial."""
    k = record["budget"].get("learnings", 1)
    return f", each the mean of {k} learnings" if k > 1 else ""


def _config(plan, budget, repeats, held_out, learnings=None):
    from wlcli.settings import TuneConfig

    table = dict(plan.recipe.tune) if plan.recipe is not None else {}
    values = {k: table[k] for k in ("trials", "repeats", "held_out", "startup", "learnings") if k in table}
    for key, value, flag in (
        ("trials", budget, "--budget"),
        ("repeats", repeats, "--repeats"),
        ("held_out", held_out, "--held-out"),
        ("learnings", learnings, "--learnings"),
    ):
        if value is not None:
            if value < 1:
                raise WlError(f"{flag} {value} is out of range: allowed is 1 or more")
            values[key] = value
    values["startup"] = min(values.get("startup", 8), values.get("trials", 30))
    return TuneConfig(**values)


def _save(folder: Path, record: dict, rows: list[dict]) -> None:
    """tune.json, trials.csv and trials.md, each written to a temporary file and renamed."""
    import pandas as pd

    from wlcli.results.store import write_text_atomic

    folder.mkdir(parents=True, exist_ok=True)
    frame = pd.DataFrame(rows)
    texts = {
        "tune.json": json.dumps(record, indent=2, default=str),
        "trials.csv": frame.to_csv(index=False),
        "trials.md": _markdown(record, frame),
    }
    for name, text in texts.items():
        write_text_atomic(folder / name, text)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _markdown(record: dict, frame) -> str:
    b, a = record["before"], record["after"]
    lines = [
        f"# wl tune: {record['method']}",
        "",
        f"World {record['world_name']}, seed {record['seed']}, scale {record['scale']}; budget "
        f"{record['budget']['trials']} trials x {record['budget']['repeats']} repetitions of the search houses"
        f"{_learnings(record)}; "
        f"before and after on {record['budget']['held_out']} held-out repetitions.",
        "",
    ]
    if b and a:
        lines += [
            f"- before (trial {b['trial']}, the starting settings): {b['score_per_100']:.2f} "
            f"[{b['ci95'][0]:.2f}, {b['ci95'][1]:.2f}]",
            f"- after (trial {a['trial']}): {a['score_per_100']:.2f} [{a['ci95'][0]:.2f}, {a['ci95'][1]:.2f}]",
            f"- changed: {', '.join(f'{k} = {_fmt(v)}' for k, v in record['changed'].items()) or 'nothing'}",
            "",
        ]
    cols = [c for c in frame.columns if c not in ("method",)]
    lines.append("| " + " | ".join(cols) + " |")
    lines.append("|" + "---|" * len(cols))
    for _, row in frame.iterrows():
        lines.append("| " + " | ".join(_fmt(row[c]) if row[c] is not None else "" for c in cols) + " |")
    return "\n".join(lines) + "\n"


def _print(record: dict, folder: Path) -> None:
    table = Table(
        title=f"{record['method']}: {record['budget']['trials']} trials x {record['budget']['repeats']} repetitions"
        f"{_learnings(record)}"
    )
    table.add_column("")
    table.add_column("held-out score", justify="right")
    table.add_column("search score", justify="right")
    for label in ("before", "after"):
        r = record[label]
        if r is None:
            table.add_row(label, "failed", "-")
            continue
        table.add_row(
            f"{label} (trial {r['trial']})",
            f"{r['score_per_100']:.2f} [{r['ci95'][0]:.2f}, {r['ci95'][1]:.2f}]",
            f"{r['search_score']:.2f}",
        )
    console.print(table)
    changed = ", ".join(f"{k} = {_fmt(v)}" for k, v in record["changed"].items()) or "nothing"
    console.print(f"changed: {changed}")
    if record["failed"]:
        console.print(f"[yellow]{record['failed']} trial(s) failed[/] (see trials.md)")
    console.print(f"[dim]saved {folder}/tune.json, trials.csv, trials.md[/]")
