# The paper's ternary layer at Gamma 2.9, f 20 Hz (Watson et al. 2024, Tables 1-4).
# Needs a GPU: warpdem run configs/paper_ternary_g2.9_f20.yaml --device cuda:0
name: paper_ternary_g2.9_f20
device: cuda:0
statistics: true
container:
  size: [0.02, 0.02, 0.12]     # [m], walls on all sides and a lid at 12 cm
  periodic: [false, false]
  lid: true
vibration:
  gamma: 2.9
  frequency: 20.0               # [Hz]
  phase: 0.0
  ramp_cycles: 0.0
gravity: 9.81
materials:
  particle: {density: 8770.0, youngs_modulus: 1.0e+8, poisson_ratio: 0.3}    # bronze, Table 1
  wall: {density: 7850.0, youngs_modulus: 1.0e+11, poisson_ratio: 0.3}       # steel, Table 3
interactions:
  particle_particle: {model: hysteretic, restitution: 0.9, static_friction: 0.5, dynamic_friction: 0.45,
                      tangential_stiffness_ratio: 1.0}                        # Table 2
  particle_wall: {model: hysteretic, restitution: 0.9, static_friction: 0.6, dynamic_friction: 0.55,
                  tangential_stiffness_ratio: 1.0}                            # Table 4
particles:
  layers:
    - {diameter: 0.00016, count: 3, species: 0}
    - {diameter: 0.00012, count: 3, species: 2}
    - {diameter: 8e-05, count: 3, species: 1}
  delta: 0.002
  jitter: 0.0005
  seed: 1
time:
  dt_fraction: 0.02
  cycles: 30
  settle_time: 0.0
output:
  snapshots_per_cycle: 8
  snapshot_every_cycles: 1
  landing_snapshots: true
  observables_per_cycle: 64
  compression: gzip
  checkpoint_every_cycles: 5
