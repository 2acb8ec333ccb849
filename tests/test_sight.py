"""The per-house sight tables (`precompute_house`) equal the plain reading: a clear Bresenham
line (`clear_line`) from the cell to each offset, for every free cell of many houses."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from wlcli.config import WorldConfig
from wlcli.world import kernels as K
from wlcli.world.engine import HouseBatch


def _plain(batch: HouseBatch, b: int, cell: int):
    """(visible offsets, wall code, plug code) of one cell, by clear_line."""
    w, cfg = batch.arrays, batch.config
    H, W, R, C = cfg.height, cfg.width, cfg.vision_radius, batch.params.code_radius
    r, c = divmod(cell, W)
    visible, wall = set(), K.NONE_VISIBLE
    for k, (dr, dc) in enumerate(zip(batch.off_dr, batch.off_dc)):
        rr, cc = r + dr, c + dc
        if not (0 <= rr < H and 0 <= cc < W):
            continue
        if k and not K.clear_line(w.cells, b, W, r, c, rr, cc):
            continue
        visible.add(k)
        if wall == K.NONE_VISIBLE and w.cells[b, rr * W + cc] & K.WALL:
            wall = batch.dir_code[dr + C, dc + C]
    plug = int(w.ws[b, K.WS_PLUG])
    pr, pc = divmod(plug, W)
    code = K.NONE_VISIBLE
    if abs(pr - r) <= R and abs(pc - c) <= R and (cell == plug or K.clear_line(w.cells, b, W, r, c, pr, pc)):
        code = batch.dir_code[pr - r + C, pc - c + C]
    return visible, wall, code


@pytest.mark.parametrize(
    "config",
    [
        WorldConfig(),
        WorldConfig(internal_walls=6, vision_radius=3),
        WorldConfig(height=12, width=20, internal_walls=5, vision_radius=6),
        WorldConfig(height=9, width=9, internal_walls=0, vision_radius=2),
    ],
)
def test_sight_tables_are_the_clear_lines_of_every_free_cell(config):
    batch = HouseBatch(config, batch=6, seed=5)
    w = batch.arrays
    for b in range(batch.batch):
        for cell in range(config.height * config.width):
            if w.cells[b, cell] & K.WALL:
                continue
            visible, wall, plug = _plain(batch, b, cell)
            got = {k for k in range(len(batch.off_dr)) if K.visible_k(w.vis, b, cell, k)}
            assert got == visible, (b, cell)
            assert w.wall_code[b, cell] == wall and w.plug_code[b, cell] == plug, (b, cell)


def test_a_sight_path_holds_exactly_the_cells_between():
    off_dr, off_dc, off_index, _ = K.offset_tables(3, 3)
    paths = K.sight_paths(off_dr, off_dc, 3)
    on = lambda k: {j for j in range(len(off_dr)) if paths[k, j >> 6] >> np.uint64(j & 63) & np.uint64(1)}  # noqa: E731
    assert on(off_index[3 + 0, 3 + 3]) == {off_index[3, 4], off_index[3, 5]}  # due east: (0, 1), (0, 2)
    assert on(off_index[3 - 1, 3 + 1]) == set()  # a neighbour: nothing between
    assert on(off_index[3 + 1, 3 + 2]) == {off_index[3, 4]}  # the corner tie keeps the animat's row (docs/engine.md)
    assert on(0) == set()


def test_row_of_divides_exactly_for_every_allowed_width():
    """The step's row arithmetic (a multiply and a shift) is floor division for every width the
    config allows and every cell of the largest grid: all cells for a few widths, both ends of the
    range and a random sample for the rest."""
    rng = np.random.default_rng(0)
    for width in range(5, 1025):
        top = 1024 * width  # cells of a 1024-row grid
        if width in (5, 16, 17, 1000, 1023, 1024):
            cells = np.arange(top, dtype=np.int64)
        else:
            cells = np.concatenate([np.arange(4 * width), np.arange(top - 4 * width, top), rng.integers(0, top, 2000)])
        got = (cells * K.row_magic(width)) >> K.ROW_SHIFT
        assert np.array_equal(got, cells // width), width


@njit(cache=False)
def _row_col_errors(prm, cells):
    bad = 0
    for cell in range(cells):
        r, c = K.row_col(cell, prm)
        if r != cell // prm.width or c != cell % prm.width or K.row_of(cell, prm) != r:
            bad += 1
    return bad


def test_the_compiled_row_arithmetic_is_exact_on_every_cell_of_every_allowed_grid():
    """The kernels' own row_of / row_col, with the Params a world builds, on every cell of the
    tallest grid (1024 rows) for every allowed width."""
    from wlcli.world.engine import make_params

    for width in range(5, 1025):
        prm = make_params(WorldConfig(height=1024, width=width, wall_length_max=3))
        assert _row_col_errors(prm, 1024 * width) == 0, width


@pytest.mark.parametrize("side", ["height", "width"])
def test_a_grid_beyond_the_row_arithmetic_is_refused(side):
    from wlcli.errors import ConfigError

    with pytest.raises(ConfigError, match=f"{side}.*5 to 1024"):
        WorldConfig(**{side: 1025})
    WorldConfig(**{side: 1024}).validate()
