"""wl: Humphrys (1996), "Action Selection methods using Reinforcement Learning", made runnable."""

__version__ = "0.1.0"
