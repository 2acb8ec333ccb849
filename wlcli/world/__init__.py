"""The house robot world: layout, batched step, sensing, rendering, the Gymnasium env."""

from wlcli.world.engine import EVENT_NAMES, STATE_NAMES, STATE_NVEC, HouseBatch, StepResult, one_hot

__all__ = ["EVENT_NAMES", "STATE_NAMES", "STATE_NVEC", "HouseBatch", "StepResult", "one_hot"]
