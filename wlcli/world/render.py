"""Pictures of one house robot world: a text map with the paper's status line, and an RGB array.

    snap = batch.snapshot(0)
    print(render_ansi(snap, status_line(100, x, 3, y, "A_p")))
    frame = render_rgb(snap)                      # uint8 [H * 16, W * 16, 3]

Pure functions over a `Snapshot` (see `wlcli.world.engine`); nothing here imports gymnasium.

One character per cell; where several things share a cell, the first of this list is drawn:

    A  the animat
    F  a human identified as family
    S  a human identified as a stranger
    H  a human not (yet) identified
    *  fire
    o  dirt
    P  the plug
    D  a door
    #  a wall
    .  a free cell

Movers come first (the animat, then humans: the robot is what a reader follows, and a human on
a cell hides what lies under it), then the hazards that change the reward (fire over dirt, since
fire costs more), then the fixed features. Humans are drawn in slot order, so of two humans on
one cell the one in the lower slot shows. The RGB picture uses the same order for the cell
colours, but draws the animat and humans as discs, so the cell under them stays visible at the
disc's corners (the plug under the animat, say).

Note: the map characters of `HouseBatch.from_text` are not these for humans: there 'F'/'S' are
unidentified and 'f'/'s' identified; here 'F'/'S' are identified and 'H' is unidentified.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wlcli.world.engine import Snapshot

ANIMAT, FAMILY, STRANGER, UNKNOWN_HUMAN = "A", "F", "S", "H"
FIRE, DIRT, PLUG, DOOR, WALL, FREE = "*", "o", "P", "D", "#", "."

COLOURS: dict[str, tuple[int, int, int]] = {
    FREE: (235, 235, 225),
    WALL: (60, 60, 70),
    DOOR: (150, 100, 50),
    PLUG: (70, 130, 230),
    DIRT: (120, 160, 60),
    FIRE: (235, 60, 30),
    UNKNOWN_HUMAN: (160, 160, 160),
    FAMILY: (40, 170, 90),
    STRANGER: (190, 40, 160),
    ANIMAT: (250, 200, 0),
}
"""RGB colour of each kind of cell content, keyed by its map character; every colour differs."""


def format_state(state: Sequence[int] | np.ndarray) -> str:
    """The state x as the paper prints it: `(0,2,9,9,7,0,4,0)`."""
    return "(" + ",".join(str(int(v)) for v in state) + ")"


def status_line(
    step: int,
    state: Sequence[int] | np.ndarray,
    action: int,
    next_state: Sequence[int] | np.ndarray,
    winner: str | None = None,
) -> str:
    """One transition in the format of the paper's Figure 1.

    `step` is the time t of `state`; the winning agent, when given, is printed in brackets:
    `100 (0,2,9,9,7,0,4,0) [A_p] (3) -> (0,1,9,9,3,0,5,0)`; without one, the `[...]` is left out.
    """
    won = f" [{winner}]" if winner is not None else ""
    return f"{int(step)} {format_state(state)}{won} ({int(action)}) -> {format_state(next_state)}"


def _human_char(human: dict) -> str:
    if not human["identified"]:
        return UNKNOWN_HUMAN
    return FAMILY if human["family"] else STRANGER


def _feature_chars(snapshot: Snapshot) -> np.ndarray:
    """[H, W] one-character strings of what lies on each cell, the movers left out."""
    s = snapshot
    grid = np.full((s.height, s.width), FREE, dtype="<U1")
    grid[s.walls] = WALL
    grid[s.doors] = DOOR
    grid[s.plug] = PLUG
    grid[s.dirt] = DIRT
    grid[s.fire] = FIRE
    return grid


def _movers(snapshot: Snapshot) -> list[tuple[int, int, str]]:
    """(row, col, char) of the humans then the animat, in drawing order (later ones cover earlier)."""
    movers = [(h["row"], h["col"], _human_char(h)) for h in reversed(snapshot.humans)]
    movers.append((snapshot.animat[0], snapshot.animat[1], ANIMAT))
    return movers


def cell_chars(snapshot: Snapshot) -> np.ndarray:
    """[H, W] array of one-character strings: what each cell shows, by the module's precedence."""
    grid = _feature_chars(snapshot)
    for row, col, char in _movers(snapshot):
        grid[row, col] = char
    return grid


def render_ansi(snapshot: Snapshot, status: str | None = None) -> str:
    """The house as text, one row of characters per grid row, then `status` on its own line if given."""
    lines = ["".join(row) for row in cell_chars(snapshot)]
    if status is not None:
        lines.append(status)
    return "\n".join(lines)


def _disc(cell_px: int) -> np.ndarray:
    """[cell_px, cell_px] bool: the pixels of a disc filling most of a cell (all of it below 3 px)."""
    centre = (cell_px - 1) / 2.0
    yy, xx = np.mgrid[0:cell_px, 0:cell_px]
    radius = max(0.42 * cell_px, 0.75)
    return (yy - centre) ** 2 + (xx - centre) ** 2 <= radius**2


def render_rgb(snapshot: Snapshot, cell_px: int = 16) -> np.ndarray:
    """The house as an RGB picture: uint8 [H * cell_px, W * cell_px, 3], colours from `COLOURS`.

    Each cell is a square of its fixed feature's colour (fire, dirt, plug, door, wall or free);
    humans and the animat are discs on top.
    """
    if cell_px < 1:
        raise ValueError(f"cell_px = {cell_px} is out of range: allowed is at least 1")
    base = _feature_chars(snapshot)
    cells = np.zeros(base.shape + (3,), dtype=np.uint8)
    for char, colour in COLOURS.items():
        cells[base == char] = colour
    image = np.repeat(np.repeat(cells, cell_px, axis=0), cell_px, axis=1)
    disc = _disc(cell_px)
    for row, col, char in _movers(snapshot):
        tile = image[row * cell_px : (row + 1) * cell_px, col * cell_px : (col + 1) * cell_px]
        tile[disc] = COLOURS[char]
    return image
