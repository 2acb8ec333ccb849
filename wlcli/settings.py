"""The settings of the two searches a recipe carries, below the experiment layer that runs them:
`GAConfig` (a recipe's [search], `wl evolve`) and `TuneConfig` (its [tune], `wl tune`).

`wlcli.recipe` checks a recipe's sections against these dataclasses without importing the
searches themselves; `wlcli.experiment.evolve` and `wlcli.experiment.tune` run them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from wlcli.agents.collection import N_AGENTS
from wlcli.errors import WlError


@dataclass(frozen=True)
class GAConfig:
    """The search's own settings."""

    population: int = 60
    """Individuals per generation (the paper: at most 60)."""
    generations: int = 30
    """Generations (the paper: at most 30)."""
    tournament: int = 3
    crossover: float = 0.9
    mutation: float = 1.0 / N_AGENTS
    """Each gene's chance of a creep step: 1/8 for the house's eight agents, as the paper's; a problem's
    search (`wlcli.experiment.problem_search`) uses 1/n for its n agents."""
    mutation_sd: float = 15.0
    """Creep mutation's standard deviation, in hundredths."""
    elites: int = 2
    fitness_repeats: int = 1
    """Protocol repetitions per fitness (the paper: one); more cut the noise the best feeds on."""
    share_q: bool = False
    """Learn the Q phase once per generation at r = 1 and scale it by each r_i (exact, docs/evolve.md)."""
    rank: str = "mean"
    """Selection and elitism rank by `mean` (a genotype's mean over all its draws) or this generation's `draw`."""
    finalists: int = 5
    """Genotypes with the best mean fitness re-scored at the end to pick one (0: the best single draw)."""
    final_pool: str = "draws"
    """Finalists are the best single `draws` (learnt collections, re-scored as they were learnt) or the best
    `genotypes` by mean (learnt afresh)."""
    final_repeats: int = 20
    """Repetitions for each finalist's selection score, and again for the pick's confirmation estimate."""

    def __post_init__(self) -> None:
        if self.rank not in ("mean", "draw"):
            raise WlError(f"rank {self.rank!r} is not allowed: allowed are mean, draw")
        if self.final_pool not in ("draws", "genotypes"):
            raise WlError(f"final_pool {self.final_pool!r} is not allowed: allowed are draws, genotypes")
        if self.finalists < 0:
            raise WlError(f"finalists {self.finalists} is out of range: allowed is 0 or more")
        if self.final_repeats < 2:
            raise WlError(f"final_repeats {self.final_repeats} is out of range: allowed is at least 2")
        if self.fitness_repeats < 1:
            raise WlError(f"--fitness-repeats {self.fitness_repeats} is out of range: allowed is at least 1")
        if self.population < 2:
            raise WlError(f"--population {self.population} is out of range: allowed is at least 2")
        if self.generations < 1:
            raise WlError(f"--generations {self.generations} is out of range: allowed is at least 1")
        if not 0 <= self.elites < self.population:
            raise WlError(f"elites {self.elites} is out of range: allowed is 0 to population - 1")
        # population and generations: wlcli.experiment.evolve.check_size, with the memory and time they take
        for name, flag, most, why in (
            ("final_repeats", "search.final_repeats", 10_000, "each is a whole protocol per finalist"),
            ("finalists", "--finalists", 10_000, "each is re-scored"),
        ):
            if getattr(self, name) > most:
                raise WlError(f"{flag} {getattr(self, name):,} is out of range: at most {most:,} ({why})")


@dataclass(frozen=True)
class TuneConfig:
    """The budget of one tune: the same for every method (recipes' [tune])."""

    trials: int = 30
    """Trials (settings tried), the starting settings included."""
    repeats: int = 3
    """Repetitions of the search houses per trial."""
    held_out: int = 20
    """Repetitions of the held-out houses for the before and after scores."""
    startup: int = 8
    """Trials drawn uniformly before TPE models the history."""
    learnings: int = 1
    """Independent learnings per trial (and for the before and after scores), each scored on the same
    houses; a trial's score is their mean [ours]. 1 is one learning a trial, as every committed tune
    has it; more keeps a learner whose learnings vary widely from picking one lucky learning."""

    def __post_init__(self) -> None:
        for name in ("trials", "repeats", "held_out", "startup", "learnings"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise WlError(f"tune.{name} = {value!r} is out of range: allowed is a whole number, at least 1")


TUNE_KEYS = tuple(f.name for f in dataclasses.fields(TuneConfig)) + ("settings", "strengths_from")
