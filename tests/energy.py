"""Host-side energy bookkeeping for tests (container frame, SI units)."""

import numpy as np


def stored_elastic_energy(sim):
    """F_n^2/(2 K_u) + |F_t|^2/(2 K_t) over open pair and wall contacts [J] (model.md section 5)."""
    p = sim.particles
    k = p.stiffness.numpy()
    kw = p.wall_stiffness.numpy()
    total = 0.0
    table = sim.neighbors.table
    cap = table.capacity
    n = sim.n
    count = table.count.numpy()
    listed = np.arange(cap)[None, :] < count[:, None]
    partner = table.partner.numpy()[: n * cap].reshape(n, cap)
    open_ = listed & (table.overlap.numpy()[: n * cap].reshape(n, cap) > 0)
    i, slot = np.nonzero(open_)
    j = partner[i, slot]
    kl = k[i] * k[j] / (k[i] + k[j])
    pp = sim.config.particle_particle
    fn = table.normal_force.numpy()[: n * cap].reshape(n, cap)[i, slot]
    ft = table.tangential_force.numpy()[: n * cap].reshape(n, cap, 3)[i, slot]
    total += np.sum(_normal_energy(fn, kl, pp)) + np.sum(np.sum(ft**2, axis=1) / (2 * pp.tangential_stiffness_ratio * kl))
    w = sim.wall_contacts
    pw = sim.config.particle_wall
    fnw = w.normal_force.numpy().reshape(n, 6)
    ftw = w.tangential_force.numpy().reshape(n, 6, 3)
    openw = w.overlap.numpy().reshape(n, 6) > 0
    iw, _ = np.nonzero(openw)
    total += np.sum(_normal_energy(fnw[openw], kw[iw], pw))
    total += np.sum(np.sum(ftw[openw] ** 2, axis=1) / (2 * pw.tangential_stiffness_ratio * kw[iw]))
    return float(total)


def _normal_energy(fn, kl, interaction):
    if interaction.model == "spring_dashpot":
        return fn**2 / (2 * kl)
    return fn**2 / (2 * kl / interaction.restitution**2)


def mechanical_energy(sim, gravity=None):
    """Kinetic + gravitational + stored elastic energy [J]."""
    g = sim.config.gravity if gravity is None else gravity
    trans, rot = sim.kinetic_energy()
    z = sim.particles.position.numpy()[:, 2]
    pe = float(np.sum(sim.particles.mass.numpy() * g * z))
    return trans + rot + pe + stored_elastic_energy(sim)
