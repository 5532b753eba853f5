"""One height field through the whole pattern analysis: spectrum, symmetry, nodes, network.

``analyze_field`` is what ``warpdem analyze`` does per frame and what a user calls on a
photograph (after ``height_field_from_image``). Frames labelled ``flat`` or ``disordered`` get
NaN wavelength and network metrics (they have no pattern to measure), so that medians over
frames skip them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import QhullError

from .heightfield import HeightField
from .network import NetworkMetrics, find_nodes, network_metrics
from .spectrum import SpectrumResult, detrended, radial_spectrum
from .symmetry import SymmetryResult, symmetry

#: Node finding on the pattern's own scale: window radius lambda/2, Gaussian smoothing lambda/8,
#: prominence 0.5 standard deviations of the smoothed field above its mean.
NODE_WINDOW = 0.5
NODE_SMOOTH = 0.125
NODE_PROMINENCE = 0.5

NAN = float("nan")


@dataclass(frozen=True)
class PatternResult:
    spectrum: SpectrumResult
    symmetry: SymmetryResult
    nodes: np.ndarray  # (M, 2) [m]; empty when there is no pattern
    network: NetworkMetrics | None

    @property
    def label(self) -> str:
        return self.symmetry.label

    @property
    def wavelength(self) -> float:
        return self.spectrum.wavelength if self.symmetry.is_pattern else NAN

    def row(self) -> dict:
        """The columns of ``landings.csv`` that come from the height field."""
        pattern = self.symmetry.is_pattern
        sp, sy, net = self.spectrum, self.symmetry, self.network
        row = {
            "wavelength": sp.wavelength if pattern else NAN,
            "wavelength_quantised": sp.quantised_wavelength if pattern else NAN,
            "wavelength_uncertainty": sp.uncertainty if pattern else NAN,
            "wavelengths_across": sy.wavelengths_across if pattern else NAN,
            "few_wavelengths": float(sy.few_wavelengths),
            "q2": sy.q2, "q4": sy.q4, "q6": sy.q6, "label": sy.label,
            "significance": sy.significance, "label_margin": sy.margin,
        }
        if net is not None:
            row.update(nodes=len(self.nodes), total_angles=net.total_angles, mean_angle=net.mean_angle,
                       complete_cells=net.complete_cells,
                       mean_edges_per_cell=float(net.edges_per_cell.mean()) if net.complete_cells else NAN,
                       p_max=net.p_max,
                       node_coordination=float(np.median(net.coordination)) if len(net.coordination) else NAN)
        elif pattern:  # a pattern with fewer than 4 nodes: counted, no network
            row.update(nodes=len(self.nodes), total_angles=0, mean_angle=NAN, complete_cells=0,
                       mean_edges_per_cell=NAN, p_max=0, node_coordination=NAN)
        else:
            row.update(nodes=NAN, total_angles=NAN, mean_angle=NAN, complete_cells=NAN,
                       mean_edges_per_cell=NAN, p_max=NAN, node_coordination=NAN)
        return row


def nodes_of(field: HeightField, wavelength: float) -> np.ndarray:
    """Pattern peaks with the window and smoothing on the pattern's own scale, on the field
    detrended as for its spectrum (uneven lighting must not hide the peaks of the darker side)."""
    if not all(field.periodic):
        field = dataclasses.replace(field, z=detrended(field, 2))
    return find_nodes(field, min_separation=NODE_WINDOW * wavelength, smooth=NODE_SMOOTH * wavelength,
                      prominence=NODE_PROMINENCE)


def analyze_field(field: HeightField, *, diameter: float | None = None, flat_rms: float | None = None,
                  rms: float | None = None, subharmonic: bool = False) -> PatternResult:
    """Spectrum, symmetry label, and (for a pattern) nodes and network metrics of one height field.

    ``diameter`` [m]: grain diameter for the flatness thresholds (default: the field's).
    ``subharmonic``: the frames around this one show its surface inverting within two landings
    (an f/2 or f/4 response, warpdem.analysis.run); a "disordered" frame is then an ``isotropic``
    pattern (:func:`~warpdem.analysis.symmetry.symmetry`), measured as a pattern.
    """
    spec = radial_spectrum(field)
    sym = symmetry(spec, rms=rms, flat_rms=flat_rms, diameter=diameter if diameter is not None else field.diameter,
                   subharmonic=subharmonic)
    nodes, net = np.zeros((0, 2)), None
    if sym.is_pattern and math.isfinite(spec.wavelength):
        nodes = nodes_of(field, spec.wavelength)
        if len(nodes) >= 4:
            try:
                net = network_metrics(nodes, field.lengths)
            except QhullError:  # degenerate node sets (all on a line)
                net = None
    return PatternResult(spectrum=spec, symmetry=sym, nodes=nodes, network=net)
