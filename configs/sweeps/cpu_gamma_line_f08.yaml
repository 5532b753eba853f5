# Issue 15 part 2 on a CPU: the CPU study layer (configs/studies/mono_cpu_g3_f089_e07.yaml) at
# f* = 0.80 across the regions of validation.md section C: flat (2.0), just above the f/2 onset
# (2.6), f/2 stripes (3.5), flat between the hexagons and f/4 (4.8), f/4 (6.2). With the two
# studies (Gamma 3 and 4.1) and the wavelength scans (cpu_wavelength_g3/_g4.1.yaml) it makes the
# reduced map. 32 cycles a point, analysed from cycle 12. Results: docs/validation.md section 2.
#   warpdem sweep configs/sweeps/cpu_gamma_line_f08.yaml --workers 2 --out SWEEP
name: cpu_gamma_line_f08
base: ../studies/mono_cpu_g3_f089_e07.yaml
set:
  time.cycles: 32
  output.checkpoint_every_cycles: 2
axes:
  vibration.gamma: [6.2, 4.8, 3.5, 2.6, 2.0]
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 12}
