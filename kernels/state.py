"""Device-side data layout: structure-of-arrays records passed to every kernel (contact tables:
:mod:`warpdem.kernels.contacts`).

All physical quantities are SI and float64 (see docs/model.md, "Precision").
"""

import warp as wp


@wp.struct
class ParticleModel:
    """What a particle is (fixed during a run), per particle, shape (N,) each."""

    radius: wp.array(dtype=wp.float64)  # [m]
    mass: wp.array(dtype=wp.float64)  # [kg]
    inv_mass: wp.array(dtype=wp.float64)  # [1/kg]
    inv_inertia: wp.array(dtype=wp.float64)  # 1 / (2/5 m r^2) [1/(kg m^2)]
    stiffness: wp.array(dtype=wp.float64)  # K_i = E_i d_i (paper Eq. 11a) [N/m]
    wall_stiffness: wp.array(dtype=wp.float64)  # K_l against a wall, 1/K = 1/K_i + 1/(E_w d_i) [N/m]
    species: wp.array(dtype=wp.int32)


@wp.struct
class ParticleState:
    """Where a particle is and how it moves (evolves every step), per particle, shape (N,) each."""

    position: wp.array(dtype=wp.vec3d)  # container frame, unwrapped on periodic axes [m]
    velocity: wp.array(dtype=wp.vec3d)  # relative to the container [m/s]
    angular_velocity: wp.array(dtype=wp.vec3d)  # [rad/s]
    force: wp.array(dtype=wp.vec3d)  # total force of the current step [N]
    torque: wp.array(dtype=wp.vec3d)  # total torque about the centre [N m]


@wp.struct
class Box:
    """Container in its own frame: [0, Lx] x [0, Ly] x [0, Lz]."""

    lengths: wp.vec3d  # [m]
    periodic: wp.vec3i  # 1 where the axis is periodic (never z)


@wp.struct
class Walls:
    """The planes the box has (``Box.present_walls``: floor, then lid and side walls where present, in
    kernels.ids.Wall order), one per column of the wall contact table; absent walls take no slot."""

    point: wp.array(dtype=wp.vec3d)  # a point on the plane [m]
    normal: wp.array(dtype=wp.vec3d)  # unit normal into the box
    velocity: wp.array(dtype=wp.vec3d)  # plane velocity in the simulation frame [m/s]


@wp.func
def minimum_image(dx: wp.vec3d, box: Box):
    """Nearest periodic image of a separation vector [m]."""
    out = dx
    for axis in range(3):
        if box.periodic[axis] != 0:
            L = box.lengths[axis]
            out[axis] = dx[axis] - L * wp.round(dx[axis] / L)
    return out
