"""warpdem: Discrete Element Method for vibrated granular layers on NVIDIA Warp.

SI units throughout. The public API::

    sim = warpdem.Simulation(config, device="cuda:0")
    sim = warpdem.Simulation.from_particles(config, positions=..., diameters=..., device="cpu")
    sim.step(n); sim.run(duration=... | cycles=...); sim.state()
    result = warpdem.run_case(config, device="cuda:0")   # headless run with outputs -> RunResult
"""

import os as _os
import sys as _sys

from ._version import __version__


def _source_checkout_kernels():
    """In a source checkout (warpdem/ beside kernels/, no warpdem/kernels), map that kernels/ to
    warpdem.kernels, as pip install does (setup.py). The checkout's own kernels win over an
    installed copy, so a checkout on PYTHONPATH never mixes its Python with another tree's kernels."""
    here = _os.path.dirname(_os.path.abspath(__file__))
    source = _os.path.join(_os.path.dirname(here), "kernels")
    if _os.path.isdir(_os.path.join(here, "kernels")) or "warpdem.kernels" in _sys.modules:
        return  # an installed package (kernels inside it), or already mapped
    if not _os.path.isfile(_os.path.join(source, "__init__.py")):
        return  # an editable install's finder provides warpdem.kernels
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "warpdem.kernels", _os.path.join(source, "__init__.py"), submodule_search_locations=[source]
    )
    module = importlib.util.module_from_spec(spec)
    _sys.modules["warpdem.kernels"] = module
    spec.loader.exec_module(module)


_source_checkout_kernels()
from .config import SimulationConfig
from .driver import RunResult, run_case
from .container import Box, Vibration
from .errors import ConfigError, ContactCapacityError, ParticleInputError, SimulationError, WarpdemError
from .layers import Layer, stratified_layers
from .materials import Interaction, Material
from .simulation import Simulation

__all__ = [
    "__version__",
    "Box",
    "ConfigError",
    "ContactCapacityError",
    "Interaction",
    "Layer",
    "Material",
    "ParticleInputError",
    "RunResult",
    "Simulation",
    "SimulationConfig",
    "SimulationError",
    "Vibration",
    "WarpdemError",
    "run_case",
    "stratified_layers",
]
