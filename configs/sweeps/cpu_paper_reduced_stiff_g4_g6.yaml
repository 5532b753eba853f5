# Issue 15 part 5: do the reduced 40 and 60 Hz statistics (cpu_paper_reduced_g4_f40.yaml,
# cpu_paper_reduced_other.yaml, E = 1e6 Pa) move with the spring, as the 20 Hz ones did
# (cpu_paper_reduced_g2.9_f20_stiff.yaml)? The same mono, binary and ternary layers, cell
# (periodic 4.032 x 4.032 mm) and drives (Gamma 6 at 60 Hz, Gamma 4 at 40 Hz), with a spring 10x
# stiffer (E = 1e7 Pa, dt = t_c/20 as there: 3.2x the steps), for 7 cycles; validation.md continues
# copies of the run folders to 10 cycles (warpdem run --resume DIR --set time.cycles=10) to compare
# them over the E = 1e6 tables' cycles 4-9.
# Run order: the cheap 60 Hz points first (26-27 min a mixture on one core, 2026-12-18), then 40 Hz
# (54-56 min a mixture); 90 min for the six, two at a time on 2 cores. Checkpoints every cycle, so an
# interrupted sweep resumes where it stopped.
#   warpdem sweep configs/sweeps/cpu_paper_reduced_stiff_g4_g6.yaml --workers 2 --out SWEEP
# Results: docs/validation.md, part 4 ("The spring at 40 and 60 Hz").
name: cpu_paper_reduced_stiff_g4_g6
base: ../paper_mono_g4_f40.yaml
set:
  container.size: [0.004032, 0.004032, 0.02]
  container.periodic: [true, true]
  container.lid: false
  materials.particle.youngs_modulus: 1.0e+7
  time.dt_fraction: 0.05
  output.checkpoint_every_cycles: 1
  time.cycles: 7
points:
  - {folder: binary_g6_f60_e1e7, vibration.gamma: 6.0, vibration.frequency: 60.0,
     particles.layers: &binary [{diameter: 1.6e-4, count: 5, species: 0},
                                {diameter: 8.0e-5, count: 4, species: 1}]}
  - {folder: ternary_g6_f60_e1e7, vibration.gamma: 6.0, vibration.frequency: 60.0,
     particles.layers: &ternary [{diameter: 1.6e-4, count: 3, species: 0},
                                 {diameter: 1.2e-4, count: 3, species: 2},
                                 {diameter: 8.0e-5, count: 3, species: 1}]}
  - {folder: mono_g6_f60_e1e7, vibration.gamma: 6.0, vibration.frequency: 60.0,
     particles.layers: &mono [{diameter: 1.6e-4, count: 7, species: 0}]}
  - {folder: binary_g4_f40_e1e7, vibration.gamma: 4.0, vibration.frequency: 40.0,
     particles.layers: *binary}
  - {folder: ternary_g4_f40_e1e7, vibration.gamma: 4.0, vibration.frequency: 40.0,
     particles.layers: *ternary}
  - {folder: mono_g4_f40_e1e7, vibration.gamma: 4.0, vibration.frequency: 40.0,
     particles.layers: *mono}
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 4}
