# Issue 15 part 3, Gamma 4.1: the two frequencies that bring the scan to six with a pattern
# (cpu_wavelength_g4.1.yaml's f* 0.6 and 1.2 formed none). Same layer, cell and settings as that
# file; 32 cycles a point, analysed from cycle 16. About 1 h a point on one CPU core.
# Results: docs/validation.md section 3.
#   warpdem sweep configs/sweeps/cpu_wavelength_g4.1_more.yaml --workers 2 --out SWEEP
name: cpu_wavelength_g4.1_more
base: ../studies/mono_cpu_g4.1_f089_e07.yaml
set:
  time.cycles: 32
  output.checkpoint_every_cycles: 2
axes:
  f_star: [0.75, 0.85]
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 16}
