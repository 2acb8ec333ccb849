"""The calibration runs of docs/calibration.md, in the order written there (SPEC §8).

Only `hand-coded` (the plain strict hierarchy) is run. Every candidate of each order is
measured (30 protocol repetitions: seeds 11, 12, 13 x 10) and printed as a Markdown row; the
first that lands in 8.6 ± 1.0 is marked taken. Run: .venv/bin/python studies/calibration/calibration_runs.py
"""

from dataclasses import replace

import numpy as np

from wlcli.config import WorldConfig
from wlcli.experiment.calibrate import calibrate

TODAY = WorldConfig(action_noise=0.0, wall_slide=False, p_grow=0.2)  # commit a0275b5's world
NOISE = [round(x, 2) for x in np.arange(0.0, 0.501, 0.05)]

ORDERS = {
    "default, step 1 (noise)": [(f"action_noise {a}", replace(TODAY, action_noise=a)) for a in NOISE],
    "default, step 2 / slide (wall_slide on, noise)": [
        (f"wall_slide, action_noise {a}", replace(TODAY, wall_slide=True, action_noise=a)) for a in NOISE
    ],
    "open (no internal walls, p_grow down)": [
        (f"p_grow {g:.3f}", replace(TODAY, internal_walls=0, p_grow=g)) for g in np.arange(0.2, -0.001, -0.025)
    ]
    + [
        (f"p_grow 0.2, p_ignite {i:.3f}", replace(TODAY, internal_walls=0, p_ignite=i))
        for i in (0.008, 0.006, 0.004, 0.002)
    ],
    "spec-1 (today's world, not calibrated)": [("as it is", TODAY)],
}

if __name__ == "__main__":
    for name, candidates in ORDERS.items():
        rows, taken = calibrate(candidates)
        print(
            f"\n### {name}\n\n| candidate | hand-coded mean | s.e. | n | in 8.6 ± 1.0 |\n| --- | ---: | ---: | ---: | --- |"
        )
        for r in rows:
            mark = "**taken**" if r is taken else ("yes" if r.lands else "no")
            print(f"| {r.label} | {r.mean:.2f} | {r.se:.2f} | {r.n} | {mark} |")
