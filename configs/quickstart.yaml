# A small vibrated layer that runs in about a minute on 2 CPU cores.
# 7 lattice layers of 0.16 mm bronze spheres (567 particles, N = 7 as in the paper) in a periodic 1.6 mm cell,
# shaken at Gamma 2.5, 200 Hz after a one-cycle ramp: the layer takes off and lands once per cycle.
# The paper's cases (107k-325k particles, 20-60 Hz) need a GPU: see README.md.
container:
  size: [1.6e-3, 1.6e-3, 6.0e-3]   # [m]
  periodic: [true, true]
  lid: false
vibration:
  gamma: 2.5          # b Omega^2 / g
  frequency: 200.0    # [Hz]
  ramp_cycles: 1.0
particles:
  layers:
    - {diameter: 1.6e-4, count: 7, species: 0}
  delta: 0.005
  jitter: 0.002
  seed: 1
time:
  cycles: 3
output:
  snapshots_per_cycle: 8
  observables_per_cycle: 32
  checkpoint_every_cycles: 1
