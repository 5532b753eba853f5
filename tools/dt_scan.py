"""Worst restitution error over random contact-onset phases vs time-step fraction.

    python tools/dt_scan.py

For each dt = fraction x t_c (t_c = pi sqrt(m*/K_l), loading branch) and restitution e,
fires 3 x 25 spheres at the floor (0.01, 0.1, 1 m/s, random onset phases) and pairs of
size ratio 1 and 3 at each other, and prints the worst |e_measured / e - 1|.
Used to choose the default fraction (docs/model.md, "Time step").
"""

import sys
from pathlib import Path

import numpy as np
import warp as wp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from impacts import pair_impacts, wall_impacts  # noqa: E402

wp.config.log_level = wp.LOG_WARNING
SPEEDS = [0.01, 0.1, 1.0]
print(f"{'dt/t_c':>7s} {'e':>4s} {'wall worst':>10s} {'pair 1:1':>9s} {'pair 3:1':>9s}")
for fraction in (1 / 20, 1 / 30, 1 / 40, 1 / 50, 1 / 80):
    for e in (0.5, 0.7, 0.9, 1.0):
        v_in, v_out, _ = wall_impacts(SPEEDS, e=e, dt_fraction=fraction)
        wall = np.max(np.abs(-v_out[:, 2] / v_in[:, 2] / e - 1))
        worst = []
        for ratio in (1.0, 3.0):
            a, b, _, _ = pair_impacts(SPEEDS, e=e, ratio=ratio, dt_fraction=fraction)
            k = len(a) // 2
            worst.append(np.max(np.abs(-(b[:k, 0] - b[k:, 0]) / (a[:k, 0] - a[k:, 0]) / e - 1)))
        print(f"{fraction:7.4f} {e:4.1f} {wall:10.2e} {worst[0]:9.2e} {worst[1]:9.2e}", flush=True)
