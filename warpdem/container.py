"""The vibrating container: box geometry and the motion s(t) of floor, walls and lid.

Simulation frame: the container's own frame. Walls are fixed planes of the box
[0, Lx] x [0, Ly] x [0, Lz]; every particle feels gravity plus the inertial force
-m s''(t) z. Positions, velocities and energies reported by warpdem are in this frame
unless a name says ``lab``; lab-frame z = z + s(t), lab-frame v_z = v_z + s'(t).

The motion is s(t) = r(t) b [sin(Omega t + phi) - sin(phi)] with the optional ramp
r(t) = (1 - cos(pi t / T_r)) / 2 for t < T_r. The kernel twin is
``warpdem.kernels.drive``; both are evaluated in float64 from t = step * dt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .kernels.ids import WALL_NAMES, Wall  # noqa: F401  (slot order of the wall contacts, one enum)


@dataclass(frozen=True)
class Box:
    """Box edges [m], periodic flags for x and y, and whether the lid is present."""

    lengths: tuple[float, float, float] = (0.02, 0.02, 0.12)
    periodic: tuple[bool, bool] = (False, False)
    lid: bool = True

    def wall_planes(self):
        """(points, inward normals, enabled) of the six walls, in WALL_NAMES order."""
        Lx, Ly, Lz = self.lengths
        points = np.array([[0, 0, 0], [0, 0, Lz], [0, 0, 0], [Lx, 0, 0], [0, 0, 0], [0, Ly, 0]], dtype=float)
        normals = np.array([[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], dtype=float)
        enabled = np.array(
            [1, int(self.lid), int(not self.periodic[0]), int(not self.periodic[0]),
             int(not self.periodic[1]), int(not self.periodic[1])],
            dtype=np.int32,
        )
        return points, normals, enabled

    def present_walls(self) -> tuple[Wall, ...]:
        """The walls the box has (floor always; lid if ``lid``; side walls of the non-periodic axes), in
        Wall order: the columns of the wall contact table (``warpdem.contacts.Contacts.wall_ids``)."""
        return tuple(Wall(k) for k in np.flatnonzero(self.wall_planes()[2]))


@dataclass(frozen=True)
class Vibration:
    """Sinusoidal vertical motion: amplitude b [m], frequency f [Hz], phase phi [rad], ramp [cycles]."""

    amplitude: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0
    ramp_cycles: float = 0.0

    @classmethod
    def from_gamma(cls, gamma, frequency, *, gravity=9.81, phase=0.0, ramp_cycles=0.0):
        """Amplitude from Gamma = b Omega^2 / g (paper Eq. 22)."""
        omega = 2.0 * math.pi * frequency
        return cls(gamma * gravity / omega**2, frequency, phase, ramp_cycles)

    @property
    def omega(self) -> float:
        return 2.0 * math.pi * self.frequency

    @property
    def period(self) -> float:
        """Drive period [s] (inf when at rest)."""
        return 1.0 / self.frequency if self.frequency > 0 else math.inf

    @property
    def ramp_time(self) -> float:
        return self.ramp_cycles * self.period if self.ramp_cycles > 0 else 0.0

    def gamma(self, gravity=9.81) -> float:
        return self.amplitude * self.omega**2 / gravity

    def _ramp(self, t):
        t = np.asarray(t, dtype=float)
        T = self.ramp_time
        if T <= 0:
            return np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
        a = math.pi / T
        inside = t < T
        r = np.where(inside, 0.5 * (1 - np.cos(a * t)), 1.0)
        dr = np.where(inside, 0.5 * a * np.sin(a * t), 0.0)
        ddr = np.where(inside, 0.5 * a * a * np.cos(a * t), 0.0)
        return r, dr, ddr

    def displacement(self, t):
        """s(t) [m]."""
        r, _, _ = self._ramp(t)
        return self.amplitude * r * (np.sin(self.omega * np.asarray(t) + self.phase) - math.sin(self.phase))

    def velocity(self, t):
        """ds/dt [m/s]."""
        r, dr, _ = self._ramp(t)
        arg = self.omega * np.asarray(t) + self.phase
        return self.amplitude * (dr * (np.sin(arg) - math.sin(self.phase)) + r * self.omega * np.cos(arg))

    def acceleration(self, t):
        """d2s/dt2 [m/s^2]."""
        r, dr, ddr = self._ramp(t)
        arg = self.omega * np.asarray(t) + self.phase
        g = np.sin(arg) - math.sin(self.phase)
        return self.amplitude * (ddr * g + 2 * dr * self.omega * np.cos(arg) - r * self.omega**2 * np.sin(arg))
