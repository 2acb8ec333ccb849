"""One registry of the action-selection methods, with the paper's own figures beside each.

The paper's figures come from its tables "General comparisons between the methods" and
"Comparisons between the methods as applied in the house robot problem" (SPEC §6).
"""

from __future__ import annotations

from dataclasses import dataclass

from wlcli.errors import WlError

RANDOM, HAND_CODED, W_LEARNING, WQ, NEGOTIATED, COLLECTIVE_HAPPINESS, COLLECTIVE_UNHAPPINESS = range(7)
Q_NET, HIERARCHICAL, W_FULL, Q_TABLE = range(7, 11)
"""The full-space methods (`wlcli.families.fullspace`): they learn over the 1.2-million-state space."""
HAND_CODED_PLUS = 11
"""The strict hierarchy with our sidesteps and go-round-walls rule: a row beyond the paper."""
AGENT_HIERARCHY = 12
"""Hierarchical Q-learning's agents under the plain hierarchy's fixed switch: a probe (issue 21)."""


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
    full_space: bool = False
    """It learns over the full state x (nets or a full table; `wlcli.families.fullspace`), not subspaces."""
    paper_memory_note: str = ""

    @property
    def family(self) -> str:
        """Which family learns and scores it: fixed (learns nothing), tabular (subspace tables), full-space."""
        if self.full_space:
            return "full-space"
        return "tabular" if self.uses_q else "fixed"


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
            "hand-coded-plus",
            HAND_CODED_PLUS,
            "Hand-coded program with sidesteps [beyond the paper]",
            "§3.2",
            False,
            False,
            False,
            "n/applicable",
            None,
            "n/applicable",
            "n/applicable",
            None,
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
        Method(
            "agent-hierarchy",
            AGENT_HIERARCHY,
            "Learnt agents, the plain hierarchy's switch [beyond the paper]",
            "§4",
            True,
            False,
            False,
            "n.xa",
            None,
            "1",
            "0",
            None,
        ),
        Method(
            "q",
            Q_NET,
            "Q-learning (monolithic, neural)",
            "§3",
            False,
            False,
            False,
            "1.Xa",
            10_800_000,
            "1",
            "0",
            6.285,
            full_space=True,
        ),
        Method(
            "hierarchical",
            HIERARCHICAL,
            "Hierarchical Q-learning",
            "§4",
            True,
            False,
            False,
            "n.xa + 1.Xn",
            9_601_440,
            "2",
            "0",
            13.641,
            full_space=True,
            paper_memory_note="the paper's 9,601,440 counts 8 switch outputs; its switch chooses among 5 agents",
        ),
        Method(
            "w-learning-full",
            W_FULL,
            "W-learning (full space)",
            "§7",
            True,
            False,
            True,
            "n.xa + n.X",
            9_601_440,
            "2",
            "0",
            14.871,
            full_space=True,
        ),
        Method(
            "q-table",
            Q_TABLE,
            "Q-learning (monolithic, lookup table) [beyond the paper]",
            "§3.2",
            False,
            False,
            False,
            "1.Xa",
            None,
            "-",
            "-",
            None,
            full_space=True,
            paper_memory_note="untested in the paper: '40 M of memory ... impractical' (§3.2)",
        ),
    )
}


def get_method(name: str) -> Method:
    """The method called `name`, or a WlError listing the allowed names."""
    try:
        return METHODS[name]
    except KeyError:
        raise WlError(f"unknown method {name!r}; allowed: {', '.join(METHODS)}") from None
