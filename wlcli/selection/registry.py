"""One registry of the action-selection methods, with the paper's own figures beside each.

The paper's figures come from its tables "General comparisons between the methods" and
"Comparisons between the methods as applied in the house robot problem" (SPEC §6).
"""

from __future__ import annotations

from dataclasses import dataclass

from wlcli.errors import WlError

RANDOM, HAND_CODED, W_LEARNING, WQ, NEGOTIATED, COLLECTIVE_HAPPINESS, COLLECTIVE_UNHAPPINESS = range(7)


@dataclass(frozen=True)
class Method:
    """What the loops and tables need to know of a method."""

    name: str
    id: int
    title: str
    section: str
    uses_q: bool
    """It reads the agents' Q tables (so a collection must learn them first)."""
    uses_w: bool
    """It keeps W tables (one value per subspace state per agent)."""
    searched: bool
    """Its collection has strengths r_i for the genetic search."""
    symbol: str
    """Memory in the paper's symbols (n agents, x subspace, X full space, a actions)."""
    paper_memory: int | None
    paper_updates_learning: str
    paper_updates_exploiting: str
    paper_score: float | None


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method("random", RANDOM, "Random actions", "-", False, False, False, "-", None, "-", "-", None),
        Method(
            "hand-coded",
            HAND_CODED,
            "Hand-coded program (strict hierarchical)",
            "§3.2",
            False,
            False,
            False,
            "n/applicable",
            None,
            "n/applicable",
            "n/applicable",
            8.612,
        ),
        Method(
            "w-learning",
            W_LEARNING,
            "W-learning (subspaces)",
            "§5",
            True,
            True,
            True,
            "n.xa + n.x",
            1600,
            "2",
            "0",
            13.446,
        ),
        Method("wq", WQ, "W=Q", "§6", True, False, True, "n.xa", 1440, "1", "1", 15.313),
        Method(
            "negotiated",
            NEGOTIATED,
            "Negotiated W-learning",
            "§8",
            True,
            False,
            True,
            "n.xa",
            1440,
            "1",
            "average 2.3",
            18.212,
        ),
        Method(
            "collective-happiness",
            COLLECTIVE_HAPPINESS,
            "Max Collective Happiness",
            "§9",
            True,
            False,
            True,
            "n.xa",
            1440,
            "1",
            "n/applicable",
            None,
        ),
        Method(
            "collective-unhappiness",
            COLLECTIVE_UNHAPPINESS,
            "Min Collective Unhappiness",
            "§10",
            True,
            True,
            True,
            "n.xa + n.x",
            1600,
            "8",
            "0",
            None,
        ),
    )
}


def get_method(name: str) -> Method:
    """The method called `name`, or a WlError listing the allowed names."""
    try:
        return METHODS[name]
    except KeyError:
        raise WlError(f"unknown method {name!r}; allowed: {', '.join(METHODS)}") from None
