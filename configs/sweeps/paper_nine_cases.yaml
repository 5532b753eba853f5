# The paper's nine cases (mono, binary, ternary at (2.9, 20 Hz), (4, 40 Hz), (6, 60 Hz)) as one sweep:
# each point equals configs/paper_<kind>_g<G>_f<F>.yaml (tests/test_sweep.py checks it).
# Needs GPUs:  warpdem sweep configs/sweeps/paper_nine_cases.yaml --local-gpus 4
name: paper_nine_cases
base: ../paper_mono_g4_f40.yaml
points:
  - {folder: mono_g2.9_f20, vibration.gamma: 2.9, vibration.frequency: 20.0, particles.layers: [{diameter: 0.00016, count: 7, species: 0}]}
  - {folder: mono_g4_f40, vibration.gamma: 4.0, vibration.frequency: 40.0, particles.layers: [{diameter: 0.00016, count: 7, species: 0}]}
  - {folder: mono_g6_f60, vibration.gamma: 6.0, vibration.frequency: 60.0, particles.layers: [{diameter: 0.00016, count: 7, species: 0}]}
  - {folder: binary_g2.9_f20, vibration.gamma: 2.9, vibration.frequency: 20.0, particles.layers: [{diameter: 0.00016, count: 5, species: 0}, {diameter: 8e-05, count: 4, species: 1}]}
  - {folder: binary_g4_f40, vibration.gamma: 4.0, vibration.frequency: 40.0, particles.layers: [{diameter: 0.00016, count: 5, species: 0}, {diameter: 8e-05, count: 4, species: 1}]}
  - {folder: binary_g6_f60, vibration.gamma: 6.0, vibration.frequency: 60.0, particles.layers: [{diameter: 0.00016, count: 5, species: 0}, {diameter: 8e-05, count: 4, species: 1}]}
  - {folder: ternary_g2.9_f20, vibration.gamma: 2.9, vibration.frequency: 20.0, particles.layers: [{diameter: 0.00016, count: 3, species: 0}, {diameter: 0.00012, count: 3, species: 2}, {diameter: 8e-05, count: 3, species: 1}]}
  - {folder: ternary_g4_f40, vibration.gamma: 4.0, vibration.frequency: 40.0, particles.layers: [{diameter: 0.00016, count: 3, species: 0}, {diameter: 0.00012, count: 3, species: 2}, {diameter: 8e-05, count: 3, species: 1}]}
  - {folder: ternary_g6_f60, vibration.gamma: 6.0, vibration.frequency: 60.0, particles.layers: [{diameter: 0.00016, count: 3, species: 0}, {diameter: 0.00012, count: 3, species: 2}, {diameter: 8e-05, count: 3, species: 1}]}
retries: 1
