"""Progress bars shared by the commands that run many jobs (`wl map`, `wl runs`)."""

from __future__ import annotations

from pathlib import Path

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from wlcli.cli.console import console


def job_progress() -> Progress:
    """A bar with a description, done of total, a free `info` field and the time elapsed."""
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        console=console,
    )


def run_jobs_with_progress(
    todo: list, label: str, out: Path, executor: str, workers: int, ray_address: str | None
) -> None:
    """`experiment.jobs.run_jobs` over `todo`, each job's folder (relative to `out`) shown as it starts."""
    from wlcli.experiment.jobs import run_jobs

    with job_progress() as progress:
        task = progress.add_task(label, total=len(todo), info="")
        run_jobs(
            todo,
            executor,
            workers,
            ray_address,
            on_start=lambda j: progress.update(task, info=str(Path(j.folder).relative_to(out))),
            on_done=lambda j: progress.advance(task),
        )
