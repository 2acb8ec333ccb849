"""`wl problem FILE.py`: the paper's methods on a problem of your own (issue 25, docs/own_problem.md)."""

from __future__ import annotations

from pathlib import Path

import typer

from wlcli.cli.app import app
from wlcli.cli.console import console


@app.command()
def problem(
    file: Path = typer.Argument(..., help="A Python file that defines PROBLEM, a wlcli.problems.Problem."),
    method: list[str] = typer.Option(None, "--method", help="A method to run (repeat it); default: every one."),
    seeds: str = typer.Option("1-2", "--seeds", help="Learning seeds, as 1-3 or 1,4."),
    episodes: int = typer.Option(50, "--episodes", help="Held-out episodes per learning."),
    max_steps: int = typer.Option(
        None, "--max-steps", help="Steps at most in a held-out episode (default: the problem's episode_steps)."
    ),
    out: str = typer.Option(None, "--out", help="Also write the tidy CSV here (a file)."),
) -> None:
    """Learn and score every method of the house robot's table (`wl methods`) on a problem you define:
    the paper's arbiters, Q-learning in a table and in nets, Hierarchical Q-learning, the problem's own
    program and random actions (docs/own_problem.md)."""
    from wlcli.cli.options import parse_seeds
    from wlcli.experiment.problem_compare import compare, markdown
    from wlcli.paths import check_out_file
    from wlcli.problems import METHODS, ProblemError
    from wlcli.problems.core import check_scoring
    from wlcli.problems.registry import load_file

    out = check_out_file(out, "--out")  # typed str: an empty --out is refused, not read as "."
    methods = tuple(method) if method else METHODS
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise ProblemError(f"--method {unknown[0]}: allowed are {', '.join(METHODS)}")
    twice = [m for i, m in enumerate(methods) if m in methods[:i]]
    if twice:
        raise ProblemError(f"--method {twice[0]} is given twice; give each method once")
    learnings = parse_seeds(seeds)
    found = load_file(file)
    max_steps = found.episode_steps if max_steps is None else max_steps
    check_scoring(episodes, max_steps, ("--episodes", "--max-steps"))
    with console.status(f"{found.name}: {len(methods)} methods"):
        tidy = compare(found, methods, seeds=learnings, episodes=episodes, max_steps=max_steps)
    console.print(markdown(tidy), markup=False, highlight=False, soft_wrap=True)
    if out is not None:
        from wlcli.paths import write_text_atomic

        out.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out, tidy.to_csv(index=False))
        console.print(f"[dim]{out}[/]")


# -- `--problem` on wl evaluate / evolve / watch / compare ------------------------------------------


def refuse_house_options(problem_name: str, **given) -> None:
    """A house-robot option given with --problem is one line and exit 2 (it would be ignored)."""
    from wlcli.problems import ProblemError

    for flag, value in given.items():
        if value not in (None, False, [], ()):
            raise ProblemError(
                f"--{flag.replace('_', '-')}: a house robot option; with --problem {problem_name} it has no meaning"
            )


def _check_method(method: str | None, allowed: tuple[str, ...], problem) -> str:
    from wlcli.problems import ProblemError

    if not method:
        raise ProblemError(f"--method is needed with --problem {problem.name}; allowed are {', '.join(allowed)}")
    if method == "hand-coded" and "program" in allowed:  # the house robot's name for its own program
        method = "program"
    if method not in allowed:
        raise ProblemError(f"--method {method}: on problem {problem.name} allowed are {', '.join(allowed)}")
    return method


def _save(out: Path, record: dict, extra: dict[str, str] | None = None, quiet: bool = False) -> None:
    """OUT/result.json (and `extra`'s files), each written whole; `out` was checked before the work."""
    import json

    from wlcli.paths import write_json_atomic, write_text_atomic

    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "result.json", json.loads(json.dumps(record, default=float)))  # numpy -> JSON
    for name, text in (extra or {}).items():
        write_text_atomic(out / name, text)
    if not quiet:
        console.print(f"[dim]{out}/result.json[/]")


def evaluate_problem(problem, method, seed: int, episodes: int | None, steps: int | None, json_out: bool, out) -> None:
    """`wl evaluate --problem P --method M`: learn at `seed`, score on held-out episodes (seed 1000 + seed)."""
    import json
    import time

    from rich.table import Table

    from wlcli.experiment.problem_compare import NAMES, _n_actions
    from wlcli.paths import check_out_dir
    from wlcli.problems import METHODS, evaluate, learn
    from wlcli.problems.core import check_scoring, memory

    out = check_out_dir(out, "--out")
    method = _check_method(method, METHODS, problem)
    episodes = 50 if episodes is None else episodes
    steps = problem.episode_steps if steps is None else steps
    check_scoring(episodes, steps, ("--episodes", "--steps"))
    start = time.perf_counter()
    with console.status(f"{problem.name}: learning {method} (seed {seed})"):
        learnt = learn(problem, method, seed=seed)
    with console.status(f"{problem.name}: scoring {method} on {episodes} episodes"):
        ev = evaluate(problem, learnt, seed=1000 + seed, episodes=episodes, max_steps=steps)
    record = {
        "problem": problem.name, "method": method, "seed": seed, "episodes": episodes, "max_steps": steps,
        "held_out_seed": 1000 + seed, "mean_return": ev["mean_return"], "ci95": ev["ci95"],
        "returns": ev["returns"], "win_share": ev["win_share"], "rounds_per_step": ev["rounds_per_step"],
        "memory": memory(problem, method, _n_actions(problem)), "learn_steps": learnt.steps,
        "learn_updates_per_step": learnt.updates / max(1, learnt.steps), "wall_s": time.perf_counter() - start,
    }  # fmt: skip
    if out is not None:
        _save(out, record, quiet=json_out)
    if json_out:
        typer.echo(json.dumps(record, default=float))
        return
    t = Table(title=f"{NAMES.get(method, method)} on {problem.name} (learning seed {seed})")
    for col in ("mean return per episode [95% CI]", "episodes", "memory", "updates per learning step"):
        t.add_column(col, justify="right")
    lo, hi = ev["ci95"]
    t.add_row(f"{ev['mean_return']:.2f} [{lo:.2f}, {hi:.2f}]", str(episodes), f"{record['memory']:,}",
              f"{record['learn_updates_per_step']:.2f}")  # fmt: skip
    console.print(t)
    if any(v > 0 for v in ev["win_share"].values()):
        console.print(
            "share of steps each agent decided: " + ", ".join(f"{k} {v:.2f}" for k, v in ev["win_share"].items())
        )
    if ev["rounds_per_step"] > 0:
        console.print(f"competition rounds per step: {ev['rounds_per_step']:.2f}")
    console.print(f"[dim]{record['wall_s']:.1f} s[/]")


def evolve_problem(
    problem,
    spec: str,
    method,
    seed: int,
    out,
    *,
    population: int | None = None,
    generations: int | None = None,
    finalists: int | None = None,
    rank: str | None = None,
    fitness_repeats: int | None = None,
    workers: int = 0,
    executor: str = "local",
    ray_address: str | None = None,
) -> None:
    """`wl evolve --problem P --method M`: the house robot's search over the problem's strengths
    (`wlcli.experiment.problem_search`) into a run folder, the pick held out; every input checked first.
    `workers` processes (or Ray tasks) score each generation, the same scores as in-process."""
    from datetime import datetime

    from wlcli.experiment import problem_search
    from wlcli.paths import check_out_dir, safe_name

    out = check_out_dir(out, "--out")
    method = _check_method(method, problem_search.SEARCHED, problem)
    ga = problem_search.search_config(problem, method, population=population, generations=generations,
                                      finalists=finalists, rank=rank, fitness_repeats=fitness_repeats)  # fmt: skip
    folder = out or Path("runs") / f"evolve-{safe_name(problem.name)}-{method}-{datetime.now():%Y%m%d-%H%M%S}"
    state = problem_search.start(folder, problem, spec, method, seed=seed, ga=ga)
    _search(folder, state, problem, workers=workers, executor=executor, ray_address=ray_address)


def resume_problem(folder: Path, state, *, workers: int = 0, executor: str = "local", ray_address: str | None = None,
                   **house) -> None:  # fmt: skip
    """`wl evolve --resume F` where F holds a problem's search: its problem, checked unchanged, carries on
    (on `workers` processes or Ray tasks if given: the same result)."""
    from wlcli.experiment import problem_search
    from wlcli.problems.registry import resolve

    refuse_house_options(state.world_name, **house)
    problem = resolve(state.world_name)
    problem_search.check_problem(state, problem, folder)
    _search(folder, state, problem, workers=workers, executor=executor, ray_address=ray_address)


def _search(folder: Path, state, problem, *, workers: int, executor: str, ray_address: str | None) -> None:
    from rich.table import Table

    from wlcli.cli.console import run_with_progress
    from wlcli.experiment import problem_search

    scorer = problem_search.Executor(problem, workers, executor, ray_address, spec=state.world_name)
    try:
        state = run_with_progress(folder, state, scorer, f"{problem.name}: evolve {state.method}")
        protocol = state.protocol
        with console.status(f"scoring the pick on {protocol['held_out_episodes']} held-out episodes"):
            found = problem_search.finish(folder, state, problem, scorer)
    finally:
        scorer.close()
    best, held = found["best"], found["held_out"]
    table = Table(title=f"{state.method} on {problem.name}: best of {state.ga['generations']} generations "
                        f"x {state.ga['population']}")  # fmt: skip
    table.add_column("measure")
    table.add_column("value", justify="right")
    if "estimate" in best:
        lo, hi = best["estimate_ci95"]
        table.add_row(f"the pick's estimate, {state.ga['final_repeats']} confirmation repetitions of "
                      f"{protocol['episodes']} episodes", f"{best['estimate']:.2f} [{lo:.2f}, {hi:.2f}]")  # fmt: skip
        table.add_row("its mean fitness in the search", f"{best['search_mean']:.2f} over {best['search_draws']} draws")
    else:
        table.add_row("search's best fitness (a max over noisy scores)", f"{best['fitness']:.2f}")
    lo, hi = held["ci95"]
    table.add_row(f"held-out mean return, {held['episodes']} episodes (seed {found['held_out_seed']})",
                  f"{held['mean_return']:.2f} [{lo:.2f}, {hi:.2f}]")  # fmt: skip
    table.add_row("strengths", ", ".join(f"{k}={v:.2f}" for k, v in found["strengths"].items()))
    table.add_row("search wall time", f"{found['wall_s']:.1f} s")
    console.print(table)
    console.print(f"[dim]{folder}: config.json, generations.csv, checkpoint.json, result.json[/]")


def watch_problem(problem, method, seed: int, steps: int, fps: float) -> None:
    """`wl watch --problem P --method M`: the learnt method acting in the first held-out episode that
    `wl evaluate --problem P --seed S` scores (the same start and action stream), frame by frame,
    until the episode ends or `steps` have been shown."""
    import time

    import numpy as np
    from rich.live import Live
    from rich.text import Text

    from wlcli.problems import METHODS, ProblemError, learn
    from wlcli.problems.core import MAX_STEPS, _Chooser, _Env

    method = _check_method(method, METHODS, problem)
    if not 1 <= steps <= MAX_STEPS:
        raise ProblemError(f"--steps {steps:,}: allowed are 1 to {MAX_STEPS:,} steps shown")
    with console.status(f"{problem.name}: learning {method} (seed {seed})"):
        learnt = learn(problem, method, seed=seed)
    env_seq, act_seq = np.random.SeedSequence(1000 + seed).spawn(2)  # as `evaluate` draws its episodes
    env = _Env(problem, int(env_seq.generate_state(1)[0]))
    rng = np.random.default_rng(act_seq)
    names = [a.name for a in problem.agents]
    total = 0.0
    chooser = _Chooser(problem, learnt, env.n_actions)
    with Live(console=console, auto_refresh=False, transient=False) as live:
        for t in range(steps):
            x = env.x
            action, k, rounds = chooser(x, rng)
            s = env.step(action)
            total += s.env_reward
            try:
                frame = env.env.render()  # a text frame where the env draws one (Ant World's)
            except NotImplementedError:
                frame = None
            except Exception as err:  # the user's env: one line, exit 2
                why = f"{type(err).__name__}: {err}"
                raise ProblemError(f"problem {problem.name}: the env's render raised {why}") from None
            lines = [f"{problem.name}: {method}, step {t + 1}"]
            if isinstance(frame, str):
                lines.append(frame)
            lines.append(f"state {x}  obeyed {names[k] if k >= 0 else '-'}  action {action}  -> {s.y}")
            lines.append(
                f"reward {s.env_reward:+.1f}  return so far {total:+.1f}" + (f"  rounds {rounds}" if rounds else "")
            )
            if problem.name == "ant":
                lines.append("A ant, X predator, N nest, o food")
            lines.append("")
            live.update(Text("\n".join(lines)), refresh=True)
            if s.terminated or s.truncated:
                break
            if fps > 0:
                time.sleep(1.0 / fps)
    console.print(f"[dim]{problem.name}, {method}: {t + 1} steps, return {total:+.1f}, seed {seed}[/]")


def compare_problem(problem, out: Path, name: str, executor: str = "local", workers: int = 0, ray_address=None) -> None:
    """`wl compare --problem P`: every method, 5 learnings each, written as OUT/<stem>.{md,csv}."""
    from wlcli.cli.progress import job_progress
    from wlcli.experiment.problem_compare import write_tables
    from wlcli.paths import check_out_dir, safe_name

    out = check_out_dir(out, "--out")
    stem = "ant_world" if name == "ant" else f"{safe_name(problem.name)}_world"
    with job_progress() as progress:
        task = progress.add_task(f"{problem.name}: every method", total=None, info="")

        def report(done, total, label):
            progress.update(task, total=total, completed=done, info=label)

        _tidy, text = write_tables(problem, out, stem=stem, max_steps=problem.episode_steps,
                                   command=f"wl compare --problem {name}", report=report, executor=executor,
                                   workers=workers, spec=name, ray_address=ray_address)  # fmt: skip
    console.print(text, markup=False, highlight=False, soft_wrap=True)
    console.print(f"[dim]{out}/{stem}.md, {out}/{stem}.csv[/]")
