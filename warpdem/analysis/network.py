"""Network metrics of a cellular pattern, in the spirit of the paper's Voronoi analysis (Table 5).

Nodes are the pattern's peaks (local maxima of the height field, or given points). Their Voronoi
diagram splits the plane into cells; two nodes are joined by a line when their cells share an
edge longer than ``edge_tolerance`` x the median line length (so the zero-length "edges" between
diagonal neighbours of a square lattice do not count). Measured:

- cells: Voronoi cells that are bounded and lie wholly inside the box are complete;
  ``edges_per_cell`` counts the edges (longer than the tolerance) of each complete cell;
- angles: at every node with a complete cell, the angles between angularly consecutive lines (a
  node with k lines has k angles); ``total_angles``, ``mean_angle`` [deg] and their distribution;
- coordination: the number of lines at each of those nodes, the real-space check beside the
  spectral Q4/Q6 (4 for square peaks, 6 for the triangular lattice of hexagon peaks);
- p: the network of cell-boundary vertices, where ridges meet (only vertices whose cells are
  all complete: a vertex on an unbounded cell or one reaching out of the box has lost edges). Voronoi vertices closer than
  ``merge_tolerance`` x the median line length are merged first (four squares meeting at a corner
  give two nearly coincident vertices once noise is added); p of a vertex is the number of
  distinct cell edges leaving it, ``p_max`` the largest. Ideal lattices: triangular nodes
  (hexagonal cells) p = 3, square p = 4, honeycomb nodes (triangular cells, the "flower") p = 6.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import Voronoi

from .heightfield import HeightField


@dataclass(frozen=True)
class NetworkMetrics:
    nodes: np.ndarray  # (M, 2) [m]
    lines: np.ndarray  # (E, 2) node index pairs
    total_angles: int
    mean_angle: float  # [deg]
    angles: np.ndarray  # all angles [deg]
    complete_cells: int
    edges_per_cell: np.ndarray  # (complete_cells,)
    vertex_degree: np.ndarray  # p of each merged boundary vertex inside the box
    p_max: int
    coordination: np.ndarray  # lines at each node with a complete cell (real-space symmetry check)


def find_nodes(field: HeightField, *, min_separation: float, prominence: float = 0.0,
               smooth: float | None = None) -> np.ndarray:
    """Local maxima [m] of the (smoothed) height field, at least ``min_separation`` [m] apart.

    A pixel is a node when it is the highest within a disk of radius ``min_separation`` around it
    (so two maxima closer than that give one node) and higher than the smoothed field's mean by
    ``prominence`` x its standard deviation; tied neighbouring maxima are one node at their
    centroid, also across periodic seams, and a single-pixel maximum is placed at the vertex of
    the parabola through it and its neighbours (sub-pixel); maxima on the outermost pixel of a walled axis are not
    nodes (a slope cut by the wall). ``smooth`` [m]: standard deviation of the Gaussian
    applied first (default ``min_separation / 4``: lambda/8 for the window radius lambda/2 that
    ``analyze`` uses, which keeps surface noise from splitting peaks; 0: none).
    """
    if smooth is None:
        smooth = 0.25 * min_separation
    modes = ["wrap" if field.periodic[1] else "nearest", "wrap" if field.periodic[0] else "nearest"]
    z = np.asarray(field.z, float)
    if smooth > 0:
        z = ndimage.gaussian_filter(z, sigma=(smooth / field.spacing[1], smooth / field.spacing[0]), mode=modes)
    rx = max(1.0, min_separation / field.spacing[0])
    ry = max(1.0, min_separation / field.spacing[1])
    hx, hy = int(np.floor(rx)), int(np.floor(ry))
    oy, ox = np.mgrid[-hy:hy + 1, -hx:hx + 1]
    footprint = (ox / rx) ** 2 + (oy / ry) ** 2 <= 1.0 + 1e-9
    # per-axis boundaries (wrap on periodic axes) by padding: scipy takes one mode for a disk
    padded = np.pad(z, ((hy, hy), (0, 0)), mode="wrap" if field.periodic[1] else "edge")
    padded = np.pad(padded, ((0, 0), (hx, hx)), mode="wrap" if field.periodic[0] else "edge")
    local_max = ndimage.maximum_filter(padded, footprint=footprint, mode="nearest")[hy:hy + z.shape[0], hx:hx + z.shape[1]]
    peaks = z == local_max
    # on a walled axis a maximum on the outermost pixel is a slope cut by the wall (the peak lies
    # beyond it, or is only half seen): not a node
    if not field.periodic[0]:
        peaks[:, [0, -1]] = False
    if not field.periodic[1]:
        peaks[[0, -1], :] = False
    peaks &= z > z.mean() + prominence * z.std()
    labels, count = ndimage.label(peaks)  # tied neighbouring maxima form one node at their centroid
    if count == 0:
        return np.zeros((0, 2))
    ny, nx = peaks.shape
    parent = np.arange(count + 1)
    for axis, periodic in ((1, field.periodic[0]), (0, field.periodic[1])):
        if not periodic:
            continue
        first = np.take(labels, 0, axis=axis)
        last = np.take(labels, -1, axis=axis)
        for a, b in zip(first, last):  # a peak cut by the seam continues on the other side
            if a and b:
                ra, rb = _find(parent, a), _find(parent, b)
                parent[max(ra, rb)] = min(ra, rb)
    roots = np.array([_find(parent, k) for k in range(count + 1)])
    iy, ix = np.nonzero(peaks)
    node = roots[labels[iy, ix]]
    out = []
    for r in np.unique(node):
        px, py = ix[node == r].astype(float), iy[node == r].astype(float)
        if field.periodic[0] and px.max() - px.min() > nx / 2:
            px = np.where(px < nx / 2, px + nx, px)  # unwrap across the seam before averaging
        if field.periodic[1] and py.max() - py.min() > ny / 2:
            py = np.where(py < ny / 2, py + ny, py)
        cx, cy = px.mean(), py.mean()
        if len(px) == 1:  # sub-pixel position: vertex of the parabola through the peak and its neighbours
            cx += _vertex_offset(z, int(px[0]), int(py[0]), 1, field.periodic[0])
            cy += _vertex_offset(z, int(px[0]), int(py[0]), 0, field.periodic[1])
        out.append((((cx + 0.5) % nx) * field.spacing[0], ((cy + 0.5) % ny) * field.spacing[1]))
    return np.array(out)


def _vertex_offset(z, ix, iy, axis, periodic):
    n = z.shape[axis]
    i = ix if axis == 1 else iy
    if not periodic and (i == 0 or i == n - 1):
        return 0.0
    lo, hi = (i - 1) % n, (i + 1) % n
    a, b, c = (z[iy, lo], z[iy, i], z[iy, hi]) if axis == 1 else (z[lo, ix], z[i, ix], z[hi, ix])
    curvature = a - 2 * b + c
    return float(np.clip(0.5 * (a - c) / curvature, -0.5, 0.5)) if curvature < 0 else 0.0


def network_metrics(nodes, lengths, *, edge_tolerance=0.2, merge_tolerance=0.2, margin=None) -> NetworkMetrics:
    """Metrics of the node network in a box [0, Lx] x [0, Ly] (see the module docstring).

    ``margin`` [m]: boundary vertices are counted only when they lie at least this far inside
    the box (default: one median line length), so the box edge does not create fake vertices.
    """
    pts = np.asarray(nodes, float)
    vor = Voronoi(pts)
    ridge_len = np.array([
        np.linalg.norm(vor.vertices[a] - vor.vertices[b]) if a >= 0 and b >= 0 else np.inf
        for a, b in vor.ridge_vertices
    ])
    dists = np.linalg.norm(pts[vor.ridge_points[:, 0]] - pts[vor.ridge_points[:, 1]], axis=1)
    scale = float(np.median(dists[np.isfinite(ridge_len)])) if np.isfinite(ridge_len).any() else float(np.median(dists))
    keep = ridge_len > edge_tolerance * scale
    lines = vor.ridge_points[keep]
    margin = scale if margin is None else margin
    in_box = lambda p: (p[:, 0] > 0) & (p[:, 0] < lengths[0]) & (p[:, 1] > 0) & (p[:, 1] < lengths[1])  # noqa: E731
    # a node is interior when its cell is complete: bounded, every vertex inside the box
    complete = np.zeros(len(pts), dtype=bool)
    edges_per_cell = []
    open_vertex = np.zeros(len(vor.vertices), dtype=bool)  # a vertex of an incomplete cell
    for i in range(len(pts)):
        region = vor.regions[vor.point_region[i]]
        if not region or -1 in region or not in_box(vor.vertices[region]).all():
            open_vertex[[v for v in region if v >= 0]] = True
            continue
        complete[i] = True
        poly = vor.vertices[region]
        sides = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
        edges_per_cell.append(int(np.count_nonzero(sides > edge_tolerance * scale)))
    edges_per_cell = np.array(edges_per_cell, dtype=int)

    # angles at interior nodes, between angularly consecutive lines
    neighbours = [[] for _ in range(len(pts))]
    for a, b in lines:
        neighbours[a].append(b)
        neighbours[b].append(a)
    angles = []
    coordination = np.array([len(neighbours[i]) for i in np.flatnonzero(complete)], dtype=int)
    for i in np.flatnonzero(complete):
        if len(neighbours[i]) < 2:
            continue
        v = pts[neighbours[i]] - pts[i]
        theta = np.sort(np.arctan2(v[:, 1], v[:, 0]))
        gaps = np.diff(np.concatenate([theta, [theta[0] + 2 * np.pi]]))
        angles.extend(np.degrees(gaps))
    angles = np.array(angles)

    # boundary-vertex network: merge close Voronoi vertices, count distinct edges leaving each
    verts = vor.vertices
    label = np.arange(len(verts))
    order = np.argsort(verts[:, 0])
    for a_idx, a in enumerate(order):  # union of vertices within merge_tolerance * scale
        for b in order[a_idx + 1:]:
            if verts[b, 0] - verts[a, 0] > merge_tolerance * scale:
                break
            if np.linalg.norm(verts[a] - verts[b]) <= merge_tolerance * scale:
                la, lb = _find(label, a), _find(label, b)
                label[max(la, lb)] = min(la, lb)
    root = np.array([_find(label, k) for k in range(len(verts))])
    edges = set()
    for (a, b), ok in zip(vor.ridge_vertices, np.isfinite(ridge_len)):
        if not ok:
            continue
        ra, rb = root[a], root[b]
        if ra != rb:
            edges.add((min(ra, rb), max(ra, rb)))
    degree = np.zeros(len(verts), dtype=int)
    for ra, rb in edges:
        degree[ra] += 1
        degree[rb] += 1
    is_root = root == np.arange(len(verts))
    centre = verts.copy()
    for r in np.flatnonzero(is_root):
        centre[r] = verts[root == r].mean(axis=0)
    # a vertex touching an incomplete cell (unbounded, or reaching out of the box: the box edge
    # or the last row of nodes of a walled box) has lost edges: not counted
    touches_open = np.zeros(len(verts), dtype=bool)
    np.logical_or.at(touches_open, root, open_vertex)
    interior = is_root & ~touches_open & (centre[:, 0] > margin) & (centre[:, 0] < lengths[0] - margin) & \
        (centre[:, 1] > margin) & (centre[:, 1] < lengths[1] - margin)
    vertex_degree = degree[interior]
    return NetworkMetrics(
        nodes=pts, lines=lines, total_angles=int(len(angles)),
        mean_angle=float(angles.mean()) if len(angles) else float("nan"), angles=angles,
        complete_cells=int(len(edges_per_cell)), edges_per_cell=edges_per_cell,
        vertex_degree=vertex_degree, p_max=int(vertex_degree.max()) if len(vertex_degree) else 0,
        coordination=coordination,
    )


def _find(label, k):
    while label[k] != k:
        label[k] = label[label[k]]
        k = label[k]
    return k
