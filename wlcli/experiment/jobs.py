"""Work made of independent jobs (a map's cells, independent runs): each job one method scored or
searched into its own folder, run in-process one after another or as Ray tasks, and resumed job
by job.

    jobs = [Job("results/map/cells/X/runs/wq", "wq", world="...", seed=1), ...]
    run_jobs(jobs, executor="ray")          # skips finished folders; a search resumes mid-way

A job is finished when its folder holds `result.json` (`pipeline.finished`); a search cut short
keeps its checkpoint and continues from it, so a job killed anywhere gives, once resumed, the
record an uninterrupted one gives.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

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
            method, None, recipe, self.seed, self.scale, repeats=self.repeats, sets=list(self.sets), world=self.world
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
    """The jobs whose folders hold no result yet."""
    return [j for j in jobs if not pipeline.finished(j.folder)]


def run_jobs(
    jobs: list[Job],
    executor: str = "local",
    workers: int = 0,
    ray_address: str | None = None,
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
