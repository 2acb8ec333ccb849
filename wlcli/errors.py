"""Domain errors. The CLI turns every one of these into a clean message and exit code 2."""

from __future__ import annotations


class WlError(Exception):
    """Base class for errors a user can act on (bad input, bad files)."""


class ConfigError(WlError):
    """A config value is out of its allowed range, or a config file is malformed."""
