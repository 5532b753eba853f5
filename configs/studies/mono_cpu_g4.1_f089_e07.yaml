# Gamma 4.1 (f/2 hexagons in the experiments, 3.76-4.42 at f* 0.6-1.4, validation.md section C)
# with the layer of configs/studies/mono_cpu_g3_f089_e07.yaml: N = 5 lattice layers of 0.16 mm
# bronze spheres, e = 0.7, a periodic 12.8 mm = 80 d cell (31,205 spheres), 88.6 Hz (f* = 0.80),
# E = 1e6 Pa, dt = t_c/20; about 65 s a cycle on one core of a 2-core machine. Results:
# docs/validation.md section 2, docs/analysis.md "Calibration on simulated layers".
#   warpdem run configs/studies/mono_cpu_g4.1_f089_e07.yaml --out RUN
name: mono_cpu_g4.1_f089_e07
device: cpu
statistics: false
container:
  size: [0.0128, 0.0128, 0.02]
  periodic: [true, true]
  lid: false
vibration:
  gamma: 4.1
  frequency: 88.6
  ramp_cycles: 2.0
gravity: 9.81
materials:
  particle: {density: 8770.0, youngs_modulus: 1.0e+6, poisson_ratio: 0.3}
  wall: {density: 7850.0, youngs_modulus: 1.0e+11, poisson_ratio: 0.3}
interactions:
  particle_particle: {model: hysteretic, restitution: 0.7, static_friction: 0.5, dynamic_friction: 0.45,
                      tangential_stiffness_ratio: 1.0}
  particle_wall: {model: hysteretic, restitution: 0.7, static_friction: 0.6, dynamic_friction: 0.55,
                  tangential_stiffness_ratio: 1.0}
particles:
  layers:
    - {diameter: 0.00016, count: 5, species: 0}
  delta: 0.002
  jitter: 0.0009
  seed: 1
time:
  dt_fraction: 0.05
  cycles: 40
  settle_time: 0.0
output:
  snapshots_per_cycle: 0
  snapshot_every_cycles: 1
  landing_snapshots: true
  observables_per_cycle: 16
  compression: gzip
  checkpoint_every_cycles: 5
