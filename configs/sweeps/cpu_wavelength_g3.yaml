# Issue 15 part 3 on a CPU: the wavelength of the CPU study layer (configs/studies/
# mono_cpu_g3_f089_e07.yaml: 5 lattice layers of 0.16 mm bronze, h = 0.80 mm, e = 0.7, E = 1e6 Pa,
# dt = t_c/20, periodic 80 d cell) against f* at Gamma 3. The sixth frequency, f* = 0.80, is that
# study's own 40-cycle run. 24 cycles a point (the f/2 pattern sets in within about 12 at
# f* = 0.8); analysed from cycle 10. About 20-45 min a point on one CPU core.
# Results: docs/validation.md section 3.
#   warpdem sweep configs/sweeps/cpu_wavelength_g3.yaml --workers 2 --out SWEEP
name: cpu_wavelength_g3
base: ../studies/mono_cpu_g3_f089_e07.yaml
set:
  time.cycles: 24
  output.checkpoint_every_cycles: 2
axes:
  f_star: [0.6, 0.7, 0.9, 1.0, 1.2]
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 10}
