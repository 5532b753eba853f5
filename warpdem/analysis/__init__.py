"""Pattern and segregation analysis on numpy arrays (no GPU): small pure functions returning
frozen dataclasses whose fields carry SI units. See docs/analysis.md for the definitions."""

from .amplitude import VerticalAmplitude, vertical_amplitude
from .heightfield import HeightField, height_field, height_field_from_image
from .local_order import FieldOrder, LocalOrder, alternating_mean, field_order, local_order, triad_skewness
from .network import NetworkMetrics, find_nodes, network_metrics
from .overlaps import OverlapStats, contact_overlaps
from .pattern import PatternResult, analyze_field
from .segregation import SegregationProfile, lacey_index, lacey_index_auto, segregation_profile
from .spectrum import SpectrumResult, radial_spectrum
from .symmetry import SymmetryResult, symmetry
from .temporal import TemporalResponse, landing_interval, temporal_response

__all__ = [
    "HeightField", "height_field", "height_field_from_image", "SpectrumResult", "radial_spectrum",
    "SymmetryResult", "symmetry", "TemporalResponse", "temporal_response", "landing_interval", "SegregationProfile",
    "segregation_profile", "lacey_index", "VerticalAmplitude", "vertical_amplitude", "NetworkMetrics",
    "find_nodes", "network_metrics", "PatternResult", "analyze_field", "lacey_index_auto", "OverlapStats",
    "contact_overlaps", "LocalOrder", "local_order", "FieldOrder", "field_order", "triad_skewness", "alternating_mean",
]
