"""Host-side energy bookkeeping for tests (container frame, SI units)."""


def stored_elastic_energy(sim):
    return sim.stored_elastic_energy()


def mechanical_energy(sim):
    """Kinetic + gravitational + stored elastic energy [J]."""
    trans, rot = sim.kinetic_energy()
    return trans + rot + sim.potential_energy() + sim.stored_elastic_energy()
