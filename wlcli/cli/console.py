"""The one place that owns rich consoles."""

from rich.console import Console

console = Console()
err_console = Console(stderr=True)


def run_with_progress(folder, state, executor, label: str):
    """`evolve.run` with a progress bar of its generations (the house's search and a problem's)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from wlcli.experiment import evolve as core

    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[info]}"),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=console) as progress:
        task = progress.add_task(label, total=state.ga["generations"], completed=state.generation, info="")

        def report(st: core.State, fitness, seconds: float) -> None:
            progress.update(
                task,
                completed=st.generation,
                info=f"best {fitness.max():.2f}  mean {fitness.mean():.2f}  {seconds:.1f} s/gen",
            )

        return core.run(folder, state, executor, report)
