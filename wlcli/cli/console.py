"""The one place that owns rich consoles."""

from rich.console import Console

console = Console()
err_console = Console(stderr=True)
