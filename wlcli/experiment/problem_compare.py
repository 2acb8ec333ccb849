"""Every method on a problem, across learnings: a table for reading and a tidy frame for programs.

tidy = compare(ANT, METHODS, seeds=(1, 2, 3, 4, 5), episodes=50, max_steps=500)
md = table(ANT, tidy)                  # the mean of the learnings with its interval, P(> program), ...
"""

from __future__ import annotations

import sys
import time

import numpy as np
import pandas as pd

from wlcli.errors import WlError
from wlcli.paths import check_out_dir, safe_name
from wlcli.problems.core import METHODS, Problem, ProblemError, check_scoring, evaluate, learn, memory, n_actions

NAMES = {
    "random": "Random actions",
    "program": "Hand-coded program (the problem's own)",
    "agent-hierarchy": "The learnt agents obeyed in the program's order (fixed switch)",
    "q-table": "Q-learning (monolithic, lookup table)",
    "q": "Q-learning (monolithic, nets)",
    "hierarchical": "Hierarchical Q-learning (switch in nets)",
    "wq": "W=Q",
    "w-learning": "W-learning (subspaces)",
    "w-learning-full": "W-learning (full space, nets)",
    "negotiated": "Negotiated W-learning",
    "collective-happiness": "Max Collective Happiness",
    "collective-unhappiness": "Min Collective Unhappiness",
}
"""Display names, as the house robot's table has them (`wl methods`)."""


def compare(
    problem: Problem,
    methods=METHODS,
    *,
    seeds=(1, 2),
    episodes: int = 50,
    max_steps: int = 200,
    report=None,
    executor: str = "local",
    workers: int = 0,
    spec: str | None = None,
    ray_address: str | None = None,
) -> pd.DataFrame:
    """One row per (method, learning seed): the mean return over `episodes` held-out episodes
    (learning at seed k, the episodes at seed 1000 + k: episode e starts from the same seed for
    every method), the values the method stores, its updates per learning step and negotiated's
    competition rounds per step. `report(done, total, label)` is told of each finished job.

    Each (method, seed) is a job of its own. executor local: in this process, or in `workers`
    processes when workers > 1; ray: one Ray task each (`ray_address` / RAY_ADDRESS, else a local
    Ray). Spreading them needs `spec`, the problem as `--problem` names it (`ant`, a file), so that
    a worker can build it; the rows are the same, in the same order, however the jobs ran."""
    from wlcli.experiment.jobs import EXECUTORS

    problem.check()
    check_scoring(episodes, max_steps, ("episodes", "max_steps"))
    if executor not in EXECUTORS:
        raise ProblemError(f"--executor {executor!r}: allowed are {', '.join(EXECUTORS)}")
    runs = []
    for method in methods:
        if (method == "program" and problem.program is None) or (
            method == "agent-hierarchy" and problem.hierarchy is None
        ):
            if len(methods) == 1:
                part = "program" if method == "program" else "hierarchy"
                raise ProblemError(f"problem {problem.name}: method {method} needs the problem's fixed {part}")
            continue
        runs += [(method, k) for k in seeds]
    if not runs:
        raise ProblemError(f"problem {problem.name}: no method to run")
    spread = executor == "ray" or workers > 1
    if spread and spec is None:
        raise ProblemError(
            f"problem {problem.name}: made in code, it runs in this process only; name it as --problem does "
            "(ant, or a file) to spread its jobs"
        )
    if spread:
        spec = _same_problem(problem, spec)
    # A job: one (method, seed), or at one seed every method that reads the Q phase's tables as they
    # stand (AS_THEY_STAND), which then shares that one Q phase.
    jobs, grouped = [], {}
    for method, k in runs:
        if method in AS_THEY_STAND:
            if k not in grouped:
                grouped[k] = len(jobs)
                jobs.append(((), k))
            jobs[grouped[k]] = (jobs[grouped[k]][0] + (method,), k)
        else:
            jobs.append(((method,), k))
    args = [(spec, ms, k, episodes, max_steps) for ms, k in jobs]
    done = []

    def finished(n, out):
        done.extend(out)
        if report is not None:
            report(len(done), len(runs), ", ".join(f"{r['method']} seed {r['seed']}" for r in out))

    if not spread:
        for n, (ms, k) in enumerate(jobs):
            finished(n, _rows(problem, ms, k, episodes, max_steps))
    elif executor == "local":
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
        try:
            for n, out in enumerate(pool.map(_job, *zip(*args, strict=True))):
                finished(n, out)
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)  # one job's error ends the rest
            raise
        pool.shutdown()
    else:
        from wlcli.experiment.cluster import connect

        ray = connect(ray_address)
        remote = ray.remote(num_cpus=1)(_job)
        refs = [remote.remote(*a) for a in args]
        try:
            for n, ref in enumerate(refs):
                finished(n, ray.get(ref))
        except BaseException:
            for ref in refs:
                ray.cancel(ref)
            raise
    order = {run: i for i, run in enumerate(runs)}
    rows = sorted(done, key=lambda r: order[(r["method"], r["seed"])])  # method by method, as asked
    return pd.DataFrame(rows)


AS_THEY_STAND = ("agent-hierarchy", "wq", "negotiated", "collective-happiness")
"""The methods whose learning is the Q phase alone: at one seed their tables are the same, bit for bit."""


def _rows(problem: Problem, methods: tuple[str, ...], k: int, episodes: int, max_steps: int) -> list[dict]:
    """One job: each of `methods` learnt at seed k (one Q phase for them all when there are several:
    they are in AS_THEY_STAND) and scored on the episodes of seed 1000 + k."""
    import dataclasses

    out, base, n_actions = [], None, _n_actions(problem)
    for method in methods:
        start = time.perf_counter()
        if len(methods) > 1:
            base = base or learn(problem, method, seed=k)
            learnt = dataclasses.replace(base, method=method)
        else:
            learnt = learn(problem, method, seed=k)
        ev = evaluate(problem, learnt, seed=1000 + k, episodes=episodes, max_steps=max_steps)
        out.append({"problem": problem.name, "method": method, "seed": k, "mean_return": ev["mean_return"],
                    "lo": ev["ci95"][0], "hi": ev["ci95"][1], "seconds": time.perf_counter() - start,
                    "memory": memory(problem, method, n_actions),
                    "learn_steps": learnt.steps, "learn_updates_per_step": learnt.updates / max(1, learnt.steps),
                    "rounds_per_step": ev["rounds_per_step"],
                    **{f"wins_{name}": v for name, v in ev["win_share"].items()}})  # fmt: skip
    return out


def _same_problem(problem: Problem, spec: str) -> str:
    """The spec a worker builds the problem from (a file's absolute path), refused unless that problem
    is `problem` in every setting a worker cannot be handed (a problem changed in code stays here)."""
    from pathlib import Path

    from wlcli.problems.registry import resolve

    if spec.endswith(".py"):
        spec = str(Path(spec).resolve())
    built = resolve(spec)
    if built is None:
        raise ProblemError(f"--problem {spec}: the house robot's commands run its compiled path, not problem jobs")

    def settings(p: Problem) -> tuple:
        plain = {k: v for k, v in vars(p).items() if not callable(v) and k not in ("agents", "extra")}
        return (tuple(sorted(plain.items())), tuple((a.name, tuple(a.senses), a.strength) for a in p.agents))

    if settings(built) != settings(problem):
        raise ProblemError(
            f"problem {problem.name}: differs from what --problem {spec} builds (a setting changed in code); "
            "its jobs can run in this process only"
        )
    return spec


def _job(spec: str, methods: tuple[str, ...], k: int, episodes: int, max_steps: int) -> list[dict]:
    """A job in a worker: the problem built from its `--problem` name, then `_rows`."""
    from wlcli.problems.registry import resolve

    return _rows(resolve(spec), methods, k, episodes, max_steps)


_n_actions = n_actions  # the problem's env built and checked (`core.open_env`), its actions counted


def markdown(tidy: pd.DataFrame) -> str:
    """Each learning's return with its interval over episodes (a quick look, `wl problem`)."""
    from wlcli.results.compare import to_markdown

    show = []
    for method, sub in tidy.groupby("method", sort=False):
        wins = {c[5:]: sub[c].mean() for c in sub.columns if c.startswith("wins_")}
        show.append({
            "method": method,
            "learnings": len(sub),
            "mean return per episode (each learning, 95% CI over its episodes)": "; ".join(
                f"{r.mean_return:.2f} [{r.lo:.2f}, {r.hi:.2f}]" for r in sub.itertuples()),
            "mean of the learnings": f"{sub.mean_return.mean():.2f}",
            "share of steps each agent decided": ", ".join(f"{k} {v:.2f}" for k, v in wins.items()) if
            any(v > 0 for v in wins.values()) else "-",
        })  # fmt: skip
    return to_markdown(pd.DataFrame(show))


def summary(tidy: pd.DataFrame) -> pd.DataFrame:
    """One row per method across its learnings: the mean return with a 95% bootstrap interval over
    the learnings, their sd, P(a learning of it beats a learning of the program: every pair of
    learnings compared, a Mann-Whitney probability with its bootstrap interval), memory, updates."""
    from wlcli.results.stats import interval_estimate, probability_of_improvement

    prog = tidy[tidy.method == "program"].sort_values("seed").mean_return.to_numpy()
    rows = []
    for method, sub in tidy.groupby("method", sort=False):
        x = sub.sort_values("seed").mean_return.to_numpy()
        m, lo, hi = interval_estimate(x, "mean", np.random.default_rng(0), resamples=20_000)  # each method alike
        p = plo = phi = np.nan
        if method != "program" and prog.size:
            p, plo, phi = probability_of_improvement(x, prog, np.random.default_rng(1))
        wins = {c[5:]: sub[c].mean() for c in sub.columns if c.startswith("wins_")}
        rows.append({"method": method, "learnings": len(x), "mean_return": m, "lo": lo, "hi": hi,
                     "sd": x.std(ddof=1) if len(x) > 1 else np.nan, "p_above_program": p, "p_lo": plo,
                     "p_hi": phi, "memory": int(sub.memory.iloc[0]),
                     "learn_updates_per_step": sub.learn_updates_per_step.mean(),
                     "rounds_per_step": sub.rounds_per_step.mean(),
                     **{f"wins_{k}": v for k, v in wins.items()}})  # fmt: skip
    return pd.DataFrame(rows)


def table(summ: pd.DataFrame) -> str:
    """The summary as Markdown, for reading."""
    from wlcli.results.compare import to_markdown

    rows = []
    for r in summ.to_dict("records"):
        wins = {k[5:]: v for k, v in r.items() if k.startswith("wins_")}
        rounds = r["rounds_per_step"]
        rows.append({
            "method": NAMES.get(r["method"], r["method"]),
            "learnings": r["learnings"],
            "mean return per episode [95% CI]": f"{r['mean_return']:.2f} [{r['lo']:.2f}, {r['hi']:.2f}]",
            "sd across learnings": "-" if np.isnan(r["sd"]) else f"{r['sd']:.2f}",
            "P(> program)": "-" if np.isnan(r["p_above_program"])
            else f"{r['p_above_program']:.2f} [{r['p_lo']:.2f}, {r['p_hi']:.2f}]",
            "memory (values)": f"{r['memory']:,}",
            "updates per learning step": "-" if r["method"] in ("random", "program")
            else f"{r['learn_updates_per_step']:.2f}",
            "competition rounds per step": f"{rounds:.2f}" if rounds > 0 else "-",
            "share of steps each agent decided": ", ".join(f"{k} {v:.2f}" for k, v in wins.items())
            if any(v > 0 for v in wins.values()) else "-",
        })  # fmt: skip
    return to_markdown(pd.DataFrame(rows))


def write_tables(
    problem: Problem,
    out_dir,
    *,
    stem: str | None = None,
    seeds=(1, 2, 3, 4, 5),
    episodes: int = 50,
    max_steps: int | None = None,
    command: str = "",
    report=None,
    **spread,
) -> tuple[pd.DataFrame, str]:
    """Every method on `problem`, `len(seeds)` learnings each: writes STEM.csv (tidy, one row per
    learning) and STEM.md (one row per method) under out_dir, each whole or not at all. Returns
    (tidy, the Markdown). `spread`: compare's executor, workers, spec and ray_address."""
    from wlcli.results.store import write_text_atomic

    stem = safe_name(stem or f"{problem.name}_world")  # a problem named ../../x writes x_world.* here
    out = check_out_dir(out_dir, "--out")
    max_steps = problem.episode_steps if max_steps is None else max_steps
    tidy = compare(problem, METHODS, seeds=seeds, episodes=episodes, max_steps=max_steps, report=report, **spread)
    summ = summary(tidy)
    text = "\n".join([
        f"# {problem.name}: every method (wlcli.problems)\n",
        f"Every method on problem `{problem.name}`, {len(seeds)} independent learnings (learning k at seed k), each",
        f"scored on {episodes} held-out episodes of at most {max_steps} steps (seed 1000 + k; episode e starts alike",
        "for every method). The mean return per episode of each learning; intervals: bootstrap over the",
        "learnings. P(> program): the chance that a learning of the method beats a learning of the problem's",
        "own program (every pair compared).",
        "Memory: values stored (for nets, the state-action space they cover, as the paper counts).",
        f"Made by `{command}`.\n" if command else "",
        table(summ),
    ])  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / f"{stem}.csv", tidy.to_csv(index=False))
    write_text_atomic(out / f"{stem}.md", text + "\n")
    return tidy, text


QUICK = (
    "random",
    "program",
    "q-table",
    "wq",
    "w-learning",
    "negotiated",
    "collective-happiness",
    "collective-unhappiness",
)
"""The methods `main` runs unless given `--all`: the references and the arbiters over subspaces, which
learn from the Q phase alone or a short W phase (the full-space learners take most of the time)."""


def main(problem: Problem, argv: list[str] | None = None, spec: str | None = None, workers: int = 1) -> None:
    """Run the `QUICK` methods on the problem (every method with `--all`) at learning seeds 1 and 2 and
    print the table; a bad problem is one line and exit 2. `spec` and `workers`: as `compare`'s (the
    problem's file, to spread its jobs over processes)."""
    argv = sys.argv[1:] if argv is None else argv
    unknown = [a for a in argv if a != "--all"]
    if unknown:
        print(f"error: {unknown[0]}: allowed is --all (every method, not only {', '.join(QUICK)})", file=sys.stderr)
        raise SystemExit(2)
    try:
        methods = METHODS if "--all" in argv else QUICK
        tidy = compare(problem, methods, max_steps=problem.episode_steps, spec=spec, workers=workers)
    except WlError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    print(markdown(tidy))
    print(f"\n{tidy.seconds.sum():.0f} s; seeds {sorted(set(tidy.seed))}; {np.unique(tidy.method).size} methods")
