"""wl: Humphrys (1996), "Action Selection methods using Reinforcement Learning", made runnable.

"SPEC §N" in the code and the docs names section N of docs/spec.md, the project's statement of the
world, the agents, the methods and the protocol.
"""

from wlcli import _numba_cache

_numba_cache.configure()  # before anything imports numba

__version__ = "0.1.0"

# Registers "wl/HouseRobot-v0" with Gymnasium, so that gymnasium.make / make_vec find it: now if
# Gymnasium is already imported, else the moment it is (so `wl --help` never imports it).
from wlcli._gym import register_when_imported  # noqa: E402

register_when_imported()
