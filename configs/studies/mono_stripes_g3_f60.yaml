# A pattern study of the mono layer (issue 13 item 11, issue 15 part 2): 6 lattice layers of 0.16 mm
# bronze spheres in a periodic 16 mm (100 d) cell, 60,000 spheres, h = 0.96 mm, at Gamma 3 and
# 60 Hz (f* = f sqrt(h/g) = 0.59): f/2 stripes in the experiments (validation.md section C; the
# wavelength there is about 3 h, 5 across the cell). Softer spring than the paper (E = 1e7 Pa, not
# 1e8: dt 3.2x longer); its effect on the pattern is not yet measured (docs/validation.md).
# Needs a GPU: warpdem run configs/studies/mono_stripes_g3_f60.yaml --device cuda:0
name: mono_stripes_g3_f60
device: cuda:0
statistics: false
container:
  size: [0.016, 0.016, 0.03]
  periodic: [true, true]
  lid: false
vibration:
  gamma: 3.0
  frequency: 60.0
  ramp_cycles: 2.0
gravity: 9.81
materials:
  particle: {density: 8770.0, youngs_modulus: 1.0e+7, poisson_ratio: 0.3}
  wall: {density: 7850.0, youngs_modulus: 1.0e+11, poisson_ratio: 0.3}
interactions:
  particle_particle: {model: hysteretic, restitution: 0.9, static_friction: 0.5, dynamic_friction: 0.45,
                      tangential_stiffness_ratio: 1.0}
  particle_wall: {model: hysteretic, restitution: 0.9, static_friction: 0.6, dynamic_friction: 0.55,
                  tangential_stiffness_ratio: 1.0}
particles:
  layers:
    - {diameter: 0.00016, count: 6, species: 0}
  delta: 0.05
  jitter: 0.02
  seed: 1
time:
  dt_fraction: 0.02
  cycles: 120
  settle_time: 0.0
output:
  snapshots_per_cycle: 0
  snapshot_every_cycles: 1
  landing_snapshots: true
  observables_per_cycle: 32
  compression: gzip
  checkpoint_every_cycles: 10
