# Issue 15 part 4, reduced to fit a CPU: the paper's other two cases, Gamma 6 at 60 Hz and Gamma 2.9
# at 20 Hz (configs/paper_*_g6_f60.yaml, paper_*_g2.9_f20.yaml), with the mono, binary and ternary
# layers in the cell of cpu_paper_reduced_g4_f40.yaml (periodic 4.032 x 4.032 mm, the paper's row
# spacings; 4,375 / 13,125 / 12,642 spheres), its soft spring (E = 1e6 Pa, dt = t_c/20) and
# statistics on. 10 cycles at 60 Hz as at 40 Hz; 8 at 20 Hz (each cycle has 2x the steps of a 40 Hz one).
# The cell holds less than one wavelength at 20 Hz: it says nothing about patterns. The layer
# recipes are the YAML anchors below (bottom to top). Run order: the long points first.
# 63 min for the six (2026-12-18), two at a time on 2 cores. Results: docs/validation.md section 4.
#   warpdem sweep configs/sweeps/cpu_paper_reduced_other.yaml --workers 2 --out SWEEP
name: cpu_paper_reduced_other
base: ../paper_mono_g4_f40.yaml
set:
  container.size: [0.004032, 0.004032, 0.02]
  container.periodic: [true, true]
  container.lid: false
  materials.particle.youngs_modulus: 1.0e+6
  time.dt_fraction: 0.05
  output.checkpoint_every_cycles: 2
points:
  - {folder: binary_g2.9_f20, vibration.gamma: 2.9, vibration.frequency: 20.0, time.cycles: 8,
     particles.layers: &binary [{diameter: 1.6e-4, count: 5, species: 0},
                                {diameter: 8.0e-5, count: 4, species: 1}]}
  - {folder: ternary_g2.9_f20, vibration.gamma: 2.9, vibration.frequency: 20.0, time.cycles: 8,
     particles.layers: &ternary [{diameter: 1.6e-4, count: 3, species: 0},
                                 {diameter: 1.2e-4, count: 3, species: 2},
                                 {diameter: 8.0e-5, count: 3, species: 1}]}
  - {folder: binary_g6_f60, vibration.gamma: 6.0, vibration.frequency: 60.0, time.cycles: 10,
     particles.layers: *binary}
  - {folder: ternary_g6_f60, vibration.gamma: 6.0, vibration.frequency: 60.0, time.cycles: 10,
     particles.layers: *ternary}
  - {folder: mono_g2.9_f20, vibration.gamma: 2.9, vibration.frequency: 20.0, time.cycles: 8,
     particles.layers: &mono [{diameter: 1.6e-4, count: 7, species: 0}]}
  - {folder: mono_g6_f60, vibration.gamma: 6.0, vibration.frequency: 60.0, time.cycles: 10,
     particles.layers: *mono}
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 4}
