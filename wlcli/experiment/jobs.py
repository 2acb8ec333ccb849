"""Work made of independent jobs (a map's cells, independent runs): each job one method scored or
searched into its own folder, run in-process one after another or as Ray tasks, and resumed job
by job.

    jobs = [Job("results/map/cells/X/runs/wq", "wq", world="...", seed=1), ...]
    run_jobs(jobs, executor="ray")          # skips finished folders; a search resumes mid-way

A job is finished when its folder holds `result.json` (`pipeline.finished`); a search cut short
keeps its checkpoint and continues from it, so a job killed anywhere gives, once resumed, the
record an uninterrupted one gives.

What a job picks up is checked before any job runs (`pending`): a finished record must be of the
job's method, world, seed, scale (and repetitions, for a scored method), a search cut short must
have been started by the job's own settings (its config.json: recipe, world, learning, scale,
seed, the search's sizes); else one WlError naming the file and what differs.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

from wlcli.errors import WlError
from wlcli.experiment import pipeline

EXECUTORS = ("local", "ray")


@dataclass(frozen=True)
class Job:
    """One method scored (fixed programs, trained learners) or searched (methods with strengths)."""

    folder: str
    method: str
    world: str
    """A world preset's name or a world file."""
    seed: int
    repeats: int | None = 20
    """Held-out protocol repetitions of a scored method, None for the scale's (a search takes its
    recipe's final_repeats)."""
    scale: str = "paper"
    recipe: str | None = None
    """Default: the method's own recipe, recipes/found/METHOD.toml, where it ships one."""
    sets: tuple[str, ...] = field(default_factory=tuple)
    """`--set SECTION.KEY=VALUE` overrides."""

    @property
    def searched(self) -> bool:
        from wlcli.selection.registry import get_method

        return get_method(self.method).searched

    def plan(self):
        """The job's resolved plan (what `wl evaluate` / `wl evolve` would run)."""
        from wlcli.experiment.plan import method_recipe, resolve

        recipe = self.recipe
        if recipe is None:
            own = method_recipe(self.method)
            recipe = own.path if own is not None else None
        method = None if recipe else self.method
        return resolve(
            method,
            recipe=recipe,
            seed=self.seed,
            scale=self.scale,
            repeats=self.repeats,
            sets=list(self.sets),
            world=self.world,
        )


def run_job(job: Job) -> str:
    """Run one job into its folder (resuming a search found there); returns the folder. Top-level and
    plain-argument, so a worker process or a Ray task can run it."""
    if pipeline.finished(job.folder):
        return job.folder
    plan = job.plan()
    if job.searched:
        pipeline.evolve_to(job.folder, plan, pipeline.search_config(plan))
    else:
        pipeline.evaluate_to(job.folder, plan)
    return job.folder


def pending(jobs: list[Job]) -> list[Job]:
    """The jobs whose folders hold no result yet, once every job's folder is checked to be its own
    (`check_finished`, `check_started`): nothing foreign is skipped as finished or resumed."""
    check_finished(jobs)
    todo = [j for j in jobs if not pipeline.finished(j.folder)]
    for job in todo:
        check_started(job)
    return todo


def check_record(
    path: Path,
    rec: dict,
    world: str,
    k: int,
    *,
    scale: str | None = None,
    repeats: int | None = None,
    method: str | None = None,
) -> None:
    """A job's record must be of `method` (default: its folder's, METHOD or evolve-METHOD), its world (the
    full name: a preset or the same file), seed k and, where the record (or its search's config.json)
    says, the scale and the held-out repetitions; else one WlError naming the file, so that no foreign
    record is skipped over as finished or mixed into an aggregate."""
    from wlcli.results.records import record_world, same_world

    try:
        made_by = rec["method"]
        score = float(rec["summary"]["score_per_100"])
    except (KeyError, TypeError, ValueError) as err:
        raise WlError(f"{path}: not a result record ({err})") from None
    folder = Path(path).parent.name
    if method is None and folder not in (made_by, f"evolve-{made_by}"):
        raise WlError(f"{path}: a record of {made_by!r} in folder {folder!r}")
    if method is not None and made_by != method:
        raise WlError(f"{path}: a record of {made_by!r}, not of {method!r}; give another --out")
    if not math.isfinite(score):
        raise WlError(f"{path}: its score is {score}, not a number a run can be aggregated by")
    made_in = record_world(rec)
    if not same_world(made_in, world):
        raise WlError(f"{path}: made in world {made_in!r}, not {world!r}; give this world its own --out")
    config = rec.get("config") or {}
    seed = config.get("seed", rec["summary"].get("seed"))
    if seed is not None and int(seed) != k:
        raise WlError(f"{path}: made at seed {seed}, but run {k} is seeded {k}")
    made_at = config.get("scale") or _search_config(Path(path).parent).get("scale")
    if scale is not None and made_at is not None and made_at != scale:
        raise WlError(f"{path}: made at --scale {made_at}, not {scale}; give each scale its own --out")
    held = rec["summary"].get("repeats")
    if repeats is not None and rec.get("kind") == "evaluate" and held is not None and held != repeats:
        raise WlError(f"{path}: scored on {held} repetitions, not the {repeats} asked; give another --out")


def _search_config(folder: Path) -> dict:
    from wlcli.experiment.evolve import CONFIG

    try:
        return json.loads((folder / CONFIG).read_text())
    except (OSError, ValueError):
        return {}


def check_finished(jobs: list[Job]) -> None:
    """Every finished job's record is the job's own (`check_record`): a folder another world, seed or
    scale wrote stops the jobs before anything is skipped or written."""
    for job in jobs:
        path = Path(job.folder) / "result.json"
        if path.is_file():
            try:
                rec = json.loads(path.read_text())
            except ValueError as err:
                raise WlError(f"{path}: not a result record ({err})") from None
            check_record(
                path,
                rec,
                job.world,
                job.seed,
                scale=job.scale,
                repeats=None if job.searched else job.repeats,
                method=job.method,
            )


def check_started(job: Job) -> None:
    """A search job cut short (its config.json or checkpoint there) must have been started by the job's own
    settings, else one WlError naming the file and the setting that differs."""
    from wlcli.experiment import evolve

    folder = Path(job.folder)
    if not job.searched or not ((folder / evolve.CONFIG).is_file() or (folder / evolve.CHECKPOINT).is_file()):
        return
    plan = job.plan()
    ga = pipeline.search_config(plan)
    evolve.check_resume(folder, {**plan.to_dict(), "ga": asdict(ga)})


def run_jobs(
    jobs: list[Job],
    executor: str = "local",
    workers: int = 0,
    ray_address: str | None = None,
    *,
    on_done: Callable[[Job], None] | None = None,
    on_start: Callable[[Job], None] | None = None,
) -> list[Job]:
    """Run every job not yet finished; returns those run.

    local: one after another in this process (each uses every core through its batches). ray: one
    task per job on an existing cluster (`ray_address` / RAY_ADDRESS) or a local Ray, each task
    given `cpus` CPUs (WL_THREADS in its environment, so its batches use those alone); `workers`
    is the CPUs per task (default 1).
    """
    if executor not in EXECUTORS:
        raise WlError(f"--executor {executor!r}: allowed are {', '.join(EXECUTORS)}")
    todo = pending(jobs)
    if executor == "local":
        for job in todo:
            if on_start is not None:
                on_start(job)
            run_job(job)
            if on_done is not None:
                on_done(job)
        return todo
    from wlcli.experiment.cluster import connect

    ray = connect(ray_address)
    cpus = max(1, workers or 1)
    remote = ray.remote(num_cpus=cpus, runtime_env={"env_vars": {"WL_THREADS": str(cpus)}})(run_job)
    refs = {}
    for job in todo:
        if on_start is not None:
            on_start(job)
        refs[remote.remote(job)] = job
    waiting = list(refs)
    while waiting:
        ready, waiting = ray.wait(waiting, num_returns=1)
        ray.get(ready[0])  # raises the task's error, if any
        if on_done is not None:
            on_done(refs[ready[0]])
    return todo
