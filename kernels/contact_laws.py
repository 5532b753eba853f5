"""Contact force laws as Warp functions (SI units, float64).

Every law here is a pure ``@wp.func`` of the contact's geometry, its history and
its coefficients, so the pair kernel and the wall kernel share one implementation
and one operand order. To add a normal model (for example Hertz-Mindlin), add a
constant below, one ``@wp.func`` and one branch in :func:`normal_force`.

Conventions: ``S`` is the overlap [m] (positive in contact), ``vn`` the normal
relative velocity of the contact points [m/s] (negative while approaching), forces
are magnitudes along the unit normal pointing from the partner to the particle [N].
"""

import warp as wp

from .ids import NormalModel

#: Walton-Braun / Rocky hysteretic linear spring (paper Eq. 9), the default.
NORMAL_HYSTERETIC = wp.constant(int(NormalModel.HYSTERETIC))
#: Linear spring-dashpot with damping from e (the LIGGGHTS/LAMMPS comparison model).
NORMAL_SPRING_DASHPOT = wp.constant(int(NormalModel.SPRING_DASHPOT))

#: Floor of the unloading branch as a fraction of the loading line (paper Eq. 9).
UNLOADING_FLOOR = wp.constant(wp.float64(1.0e-3))


@wp.struct
class InteractionParams:
    """Coefficients of one interaction type (particle-particle or particle-wall)."""

    model: wp.int32  # NORMAL_* constant
    restitution: wp.float64  # e, (0, 1]
    mu_static: wp.float64  # static friction coefficient
    mu_dynamic: wp.float64  # dynamic (sliding) friction coefficient
    tangential_ratio: wp.float64  # K_t / K_l
    damping_factor: wp.float64  # spring-dashpot: -ln e / sqrt(pi^2 + ln^2 e); 0 for e = 1
    rolling_resistance: wp.float64  # mu_r of the rolling spring (0: no rolling resistance)


@wp.func
def hysteretic_normal(
    S: wp.float64, S_prev: wp.float64, F_prev: wp.float64, k_load: wp.float64, restitution: wp.float64
):
    """Hysteretic linear spring, paper Eq. 9 with K_u = K_l / e^2 (Eq. 12). Returns F [N] >= 0."""
    k_unload = k_load / (restitution * restitution)
    dS = S - S_prev
    F = wp.float64(0.0)
    if dS >= wp.float64(0.0):
        F = wp.min(F_prev + k_unload * dS, k_load * S)
    else:
        F = wp.max(F_prev + k_unload * dS, UNLOADING_FLOOR * k_load * S)
    return F


@wp.func
def spring_dashpot_normal(
    S: wp.float64, vn: wp.float64, k_load: wp.float64, m_eff: wp.float64, damping_factor: wp.float64
):
    """Linear spring-dashpot, F = K S - c vn with c = 2 sqrt(m* K) (-ln e)/sqrt(pi^2 + ln^2 e).

    No clamp: the force may turn attractive near the end of a contact, as in LAMMPS
    ``gran/hooke`` without limit_damping. Returns F [N].
    """
    c = wp.float64(2.0) * wp.sqrt(m_eff * k_load) * damping_factor
    return k_load * S - c * vn


@wp.func
def normal_force(
    p: InteractionParams,
    S: wp.float64,
    S_prev: wp.float64,
    F_prev: wp.float64,
    vn: wp.float64,
    k_load: wp.float64,
    m_eff: wp.float64,
):
    """Dispatch on the interaction's normal model. Returns the normal force magnitude [N]."""
    F = wp.float64(0.0)
    if p.model == NORMAL_SPRING_DASHPOT:
        F = spring_dashpot_normal(S, vn, k_load, m_eff, p.damping_factor)
    else:
        F = hysteretic_normal(S, S_prev, F_prev, k_load, p.restitution)
    return F


@wp.func
def rotate_into_plane(ft: wp.vec3d, n: wp.vec3d):
    """Project a stored tangential force onto the plane normal to n, keeping its magnitude."""
    magnitude = wp.length(ft)
    projected = ft - wp.dot(ft, n) * n
    plen = wp.length(projected)
    if plen > wp.float64(0.0):
        projected = projected * (magnitude / plen)
    return projected


@wp.func
def coulomb_tangential(
    ft_prev: wp.vec3d,
    dst: wp.vec3d,
    k_tangential: wp.float64,
    fn: wp.float64,
    mu_static: wp.float64,
    mu_dynamic: wp.float64,
    sliding: wp.int32,
):
    """Linear elastic-frictional tangential law (paper Eqs. 13-14).

    ``ft_prev`` is the stored force already rotated into the current tangent plane,
    ``dst`` the tangential displacement increment [m] of this particle's contact point
    relative to the partner's. A sticking contact starts sliding when the trial force
    exceeds mu_s Fn; a sliding contact carries mu_d Fn and sticks again once the trial
    force falls below mu_d Fn. Returns (tangential force [N], sliding flag).
    """
    trial = ft_prev - k_tangential * dst
    tlen = wp.length(trial)
    fn_pos = wp.max(fn, wp.float64(0.0))
    cap = mu_static * fn_pos
    if sliding != 0:
        cap = mu_dynamic * fn_pos
    ft = trial
    new_sliding = wp.int32(0)
    if tlen > cap:
        new_sliding = wp.int32(1)
        if tlen > wp.float64(0.0):
            ft = trial * (mu_dynamic * fn_pos / tlen)
    return ft, new_sliding


@wp.func
def rolling_spring(
    m_prev: wp.vec3d, dtheta: wp.vec3d, k_rolling: wp.float64, fn: wp.float64, mu_rolling: wp.float64,
    r_eff: wp.float64,
):
    """Elastic-plastic spring rolling resistance (Ai et al. 2011, model C).

    ``m_prev`` is the stored rolling moment on the row's particle [N m], already rotated
    into the current tangent plane; ``dtheta`` the rolling part (normal component removed)
    of this step's relative rotation [rad]. The trial moment m_prev - K_r dtheta is capped
    at mu_r R* F_n. Returns the rolling moment on the row's particle [N m].
    """
    trial = m_prev - k_rolling * dtheta
    cap = mu_rolling * r_eff * wp.max(fn, wp.float64(0.0))
    tlen = wp.length(trial)
    if tlen > cap:  # cap >= 0, so tlen > 0 here
        trial = trial * (cap / tlen)
    return trial


@wp.func
def rolling_stiffness(p: InteractionParams, k_load: wp.float64, r_eff: wp.float64):
    """K_r = K_t R*^2 [N m/rad] (Iwashita and Oda 1998, as in Ai et al. 2011)."""
    return p.tangential_ratio * k_load * r_eff * r_eff


@wp.func
def stored_energy(
    p: InteractionParams, S: wp.float64, fn: wp.float64, ft: wp.vec3d, mr: wp.vec3d, k_load: wp.float64,
    r_eff: wp.float64,
):
    """Elastic energy held by an open contact [J].

    Hysteretic: F_n^2 / (2 K_u) (returned on unloading along K_u); spring-dashpot: K S^2 / 2;
    tangential: |F_t|^2 / (2 K_t); rolling (when on): |M_r|^2 / (2 K_r).
    """
    normal = wp.float64(0.0)
    if p.model == NORMAL_SPRING_DASHPOT:
        normal = wp.float64(0.5) * k_load * S * S
    else:
        normal = fn * fn * p.restitution * p.restitution / (wp.float64(2.0) * k_load)
    e = normal + wp.dot(ft, ft) / (wp.float64(2.0) * p.tangential_ratio * k_load)
    if p.rolling_resistance > wp.float64(0.0):
        e += wp.dot(mr, mr) / (wp.float64(2.0) * rolling_stiffness(p, k_load, r_eff))
    return e
