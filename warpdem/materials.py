"""Materials, interaction coefficients and the stiffness rules of the paper (Eqs. 10-12).

Defaults are the paper's Tables 1-4: bronze particles (soft, E = 100 MPa) and steel
walls; SI units throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .kernels.ids import NORMAL_MODELS  # noqa: F401  (config name -> kernel value: one enum)


@dataclass(frozen=True)
class Material:
    """Bulk material: density [kg/m^3], Young's modulus [Pa], Poisson ratio [-]."""

    density: float
    youngs_modulus: float
    poisson_ratio: float = 0.3


@dataclass(frozen=True)
class Interaction:
    """Coefficients of one interaction type (paper Tables 2 and 4).

    ``model`` is ``"hysteretic"`` (paper Eq. 9, default) or ``"spring_dashpot"``.
    ``tangential_stiffness_ratio`` is K_t / K_l. ``rolling_resistance`` is the coefficient
    mu_r [-] of the elastic-plastic rolling spring (moment capped at mu_r R* F_n, stiffness
    K_t R*^2); 0, the paper's setup, turns it off.
    """

    restitution: float
    static_friction: float
    dynamic_friction: float
    tangential_stiffness_ratio: float = 1.0
    model: str = "hysteretic"
    rolling_resistance: float = 0.0

    @property
    def has_rolling_resistance(self) -> bool:
        """Whether contacts of this type carry a rolling moment (mu_r > 0)."""
        return self.rolling_resistance > 0.0

    @property
    def damping_factor(self) -> float:
        """-ln e / sqrt(pi^2 + ln^2 e), the spring-dashpot damping factor (0 for e = 1)."""
        ln_e = math.log(self.restitution)
        return -ln_e / math.sqrt(math.pi**2 + ln_e**2)


BRONZE = Material(density=8770.0, youngs_modulus=1.0e8, poisson_ratio=0.3)
STEEL = Material(density=7850.0, youngs_modulus=1.0e11, poisson_ratio=0.3)
PAPER_PARTICLE_PARTICLE = Interaction(restitution=0.9, static_friction=0.5, dynamic_friction=0.45)
PAPER_PARTICLE_WALL = Interaction(restitution=0.9, static_friction=0.6, dynamic_friction=0.55)


def sphere_mass(diameter, density):
    """Mass [kg] of spheres of the given diameter [m] (array or scalar)."""
    return density * math.pi / 6.0 * diameter**3


def particle_stiffness(diameter, material: Material):
    """K_i = E_i d_i (paper Eq. 11a) [N/m]."""
    return material.youngs_modulus * diameter


def series(k1, k2):
    """Stiffness of two springs in series (paper Eq. 10) [N/m]."""
    return k1 * k2 / (k1 + k2)


def wall_loading_stiffness(diameter, particle: Material, wall: Material):
    """K_l of a particle against a wall, 1/K_l = 1/(E_i d_i) + 1/(E_w d_i) (Eqs. 10b, 11b) [N/m]."""
    return series(particle_stiffness(diameter, particle), wall.youngs_modulus * diameter)


def contact_duration(m_eff, k_load):
    """Half period pi sqrt(m*/K_l) [s] of the loading spring: the reference contact time t_c."""
    return math.pi * math.sqrt(m_eff / k_load)


def shortest_contact_duration(diameters, particle: Material, wall: Material) -> float:
    """Smallest t_c [s] over the particle-particle and particle-wall contacts of a set of sizes.

    Pairs considered: smallest with smallest, smallest with largest, smallest with a wall
    (for equal density and modulus these bound every pair, since t_c grows with size).
    """
    d_min = float(min(diameters))
    d_max = float(max(diameters))
    m_min = sphere_mass(d_min, particle.density)
    m_max = sphere_mass(d_max, particle.density)
    k_min = particle_stiffness(d_min, particle)
    k_max = particle_stiffness(d_max, particle)
    candidates = [
        contact_duration(m_min / 2.0, k_min / 2.0),
        contact_duration(m_min * m_max / (m_min + m_max), series(k_min, k_max)),
        contact_duration(m_min, wall_loading_stiffness(d_min, particle, wall)),
    ]
    return min(candidates)


#: Smallest restitution of the hysteretic law whose unloading branch (K_u = K_l / e^2) the
#: default step dt_fraction x t_c resolves as validated (docs/model.md, time-step table).
RESOLVED_RESTITUTION = 0.5


def unloading_time_factor(*interactions: Interaction) -> float:
    """Factor (<= 1) [-] on the loading-branch contact time t_c for sizing the automatic step.

    The hysteretic unloading branch is stiffer than loading by 1/e^2 (its half period is e t_c).
    The default dt_fraction is validated down to e = 0.5; below, the step shrinks by
    e / 0.5 so that omega_u dt stays at its e = 0.5 value. Spring-dashpot interactions: 1.
    """
    es = [i.restitution for i in interactions if i.model == "hysteretic"]
    return min([1.0] + [e / RESOLVED_RESTITUTION for e in es])


def automatic_time_step(contact_time: float, dt_fraction: float, *interactions: Interaction) -> float:
    """The automatic step [s]: dt_fraction x the shortest contact time [s] x unloading_time_factor."""
    return dt_fraction * contact_time * unloading_time_factor(*interactions)


def hysteretic_restitution(e: float, floor: float = 1.0e-3) -> float:
    """Restitution [-] of an isolated collision under the hysteretic law, unloading floor included.

    Loading to S_max along K_l, unloading along K_u = K_l / e^2 down to the floor line
    floor K_l S, which it meets at S_m = S_max (1 - e^2) / (1 - floor e^2), then along that line
    to S = 0: e_law^2 = e^2 (1 - (floor S_m/S_max)^2) + floor (S_m/S_max)^2. Equals e to 2e-5
    for e = 0.9, but 0.0332 for e = 0.01: the floor branch returns more energy than K_u does.
    """
    s_m = (1.0 - e * e) / (1.0 - floor * e * e)
    return math.sqrt(e * e * (1.0 - (floor * s_m) ** 2) + floor * s_m * s_m)


#: Initial-overlap tolerance [-] (fraction of the radius) when gravity sets no larger scale.
ROUND_OFF_OVERLAP = 1.0e-6


def resting_overlap_bound(diameters, particle: Material, wall: Material, gravity: float) -> float:
    """Largest overlap [m] a contact of this particle set can hold at rest under gravity [m/s^2].

    At rest the floor forces add up to the set's weight W, so no floor contact carries more;
    a suddenly loaded spring overshoots to twice its static load, and the softest contact
    (smallest with smallest, or smallest against a wall) deflects most: 2 W / K_l,min.
    """
    d = np.asarray(diameters, dtype=float).reshape(-1)
    weight = float(np.sum(sphere_mass(d, particle.density))) * abs(gravity)
    d_min = float(d.min())
    k_min = min(particle_stiffness(d_min, particle) / 2.0, wall_loading_stiffness(d_min, particle, wall))
    return 2.0 * weight / k_min


def default_overlap_tolerance(diameters, particle: Material, wall: Material, gravity: float) -> float:
    """Initial-overlap tolerance [-] of ``Simulation.from_particles``, as a fraction of the smallest radius.

    The resting-overlap bound above over the smallest radius (so a settled bed passes), never
    below ROUND_OFF_OVERLAP. Diameters that are not finite and positive are left to the validator.
    """
    d = np.asarray(diameters, dtype=float).reshape(-1)
    d = d[np.isfinite(d) & (d > 0)]
    if d.size == 0:
        return ROUND_OFF_OVERLAP
    return max(ROUND_OFF_OVERLAP, resting_overlap_bound(d, particle, wall, gravity) / (0.5 * float(d.min())))
