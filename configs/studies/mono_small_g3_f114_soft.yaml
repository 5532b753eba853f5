# The smallest pattern study that fits a CPU (about 30 min for 100 cycles on one core): 3 lattice
# layers of 0.16 mm bronze spheres in a periodic 6.4 mm (40 d) cell, 4,800 spheres, h = 0.48 mm,
# Gamma 3, 114 Hz (f* = 0.80: f/2 stripes in the experiments, validation.md section C; wavelength
# about 2.5 h = 7.4 d, 5.4 across the cell). A very soft spring (E = 1e6 Pa, 100x softer than the
# paper) to make it affordable; its effect on the pattern is not measured (docs/validation.md).
#   warpdem run configs/studies/mono_small_g3_f114_soft.yaml --device cpu
name: mono_small_g3_f114_soft
device: cpu
statistics: false
container:
  size: [0.0064, 0.0064, 0.02]
  periodic: [true, true]
  lid: false
vibration:
  gamma: 3.0
  frequency: 114.0
  ramp_cycles: 2.0
gravity: 9.81
materials:
  particle: {density: 8770.0, youngs_modulus: 1.0e+6, poisson_ratio: 0.3}
  wall: {density: 7850.0, youngs_modulus: 1.0e+11, poisson_ratio: 0.3}
interactions:
  particle_particle: {model: hysteretic, restitution: 0.9, static_friction: 0.5, dynamic_friction: 0.45,
                      tangential_stiffness_ratio: 1.0}
  particle_wall: {model: hysteretic, restitution: 0.9, static_friction: 0.6, dynamic_friction: 0.55,
                  tangential_stiffness_ratio: 1.0}
particles:
  layers:
    - {diameter: 0.00016, count: 3, species: 0}
  delta: 0.002
  jitter: 0.0009
  seed: 1
time:
  dt_fraction: 0.02
  cycles: 100
  settle_time: 0.0
output:
  snapshots_per_cycle: 0
  snapshot_every_cycles: 1
  landing_snapshots: true
  observables_per_cycle: 16
  compression: gzip
  checkpoint_every_cycles: 5
