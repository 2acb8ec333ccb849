"""The tuples the world's kernels take: a batch's arrays (`WorldArrays`), its scalars (`Params`) and
the bundle of both with the step's buffers (`Worlds`). Their own module so that `engine` (which
fills them) and `fast` (which rebuilds them inside a C-callable step) both import them."""

from __future__ import annotations

from collections import namedtuple

WorldArrays = namedtuple(
    "WorldArrays",
    "cells ws hum fire_list doors door_dist vis wall_code plug_code ign_list ign_index rng scratch "
    "sight_walls sight_paths",
)
"""Structure of arrays for a batch; every array's first axis is the world b, except sight_paths
(the lines of sight of the offsets, one table for every world: `kernels.sight_paths`)."""

Params = namedtuple(
    "Params",
    "height width doors_min doors_max internal_walls wall_length_min wall_length_max initial_dirt "
    "bag_capacity p_enter p_family p_path p_dirt p_ignite p_grow large_fire vision_radius "
    "smoke_radius id_distance house_attempts action_noise wall_slide burn_after code_radius row_magic",
)
"""The scalars of a WorldConfig, as the kernels read them."""

Worlds = namedtuple("Worlds", "w prm off_dr off_dc off_index dir_code obs events points")
"""A batch as the compiled loops take it (`HouseBatch.worlds`): its arrays (WorldArrays), its
rates (Params), the movement tables (offsets and their direction codes), and the buffers the
step writes: the observation [B, 8], the events [B, N_EVENTS] and the points [8]."""
