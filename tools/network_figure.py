"""Draw docs/img/network.png: what network_metrics measures, on the three ideal lattices.

    python tools/network_figure.py

Nodes (peaks, black dots), lines between nodes whose Voronoi cells share an edge (blue), the
cells' edges (grey) and the merged cell-boundary vertices labelled with p (red).
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.spatial import Voronoi  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_analysis_patterns import lattice  # noqa: E402

from warpdem.analysis.network import network_metrics  # noqa: E402

fig, axes = plt.subplots(1, 3, figsize=(12, 4.3))
for ax, (kind, title) in zip(axes, [("square", "square peaks: squares, p = 4"),
                                    ("triangular", "triangular peaks: hexagons, p = 3"),
                                    ("honeycomb", "honeycomb peaks: triangles, p = 6")]):
    pts, box = lattice(kind, n=6)
    m = network_metrics(pts, box)
    vor = Voronoi(pts)
    for a, b in vor.ridge_vertices:
        if a >= 0 and b >= 0:
            ax.plot(*vor.vertices[[a, b]].T, color="0.7", lw=1)
    for a, b in m.lines:
        ax.plot(*pts[[a, b]].T, color="tab:blue", lw=1.2)
    ax.plot(*pts.T, "k.", ms=6)
    centre = 0.5 * np.array(box)
    ax.set_title(f"{title}\nmean angle {m.mean_angle:.0f} deg, edges/cell {np.median(m.edges_per_cell):.0f}, "
                 f"p_max {m.p_max}", fontsize=9)
    ax.set_xlim(centre[0] - 2.5e-3, centre[0] + 2.5e-3)
    ax.set_ylim(centre[1] - 2.5e-3, centre[1] + 2.5e-3)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
fig.tight_layout(rect=(0, 0, 1, 0.93))
out = Path(__file__).resolve().parents[1] / "docs" / "img" / "network.png"
fig.savefig(out, dpi=90)
print(out)
