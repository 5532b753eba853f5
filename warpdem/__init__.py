"""warpdem: Discrete Element Method for vibrated granular layers on NVIDIA Warp.

SI units throughout. The public API::

    sim = warpdem.Simulation(config, device="cuda:0")
    sim = warpdem.Simulation.from_particles(config, positions=..., diameters=..., device="cpu")
    sim.step(n); sim.run(duration=... | cycles=...); sim.state()
"""

from ._version import __version__
from .config import SimulationConfig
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
    "Simulation",
    "SimulationConfig",
    "SimulationError",
    "Vibration",
    "WarpdemError",
    "stratified_layers",
]
