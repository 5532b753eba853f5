# Issue 15 part 3 on a CPU, the second Gamma: as cpu_wavelength_g3.yaml at Gamma 4.1 (f/2
# hexagons in the experiments, validation.md section C; the flights period-double). The sixth
# frequency, f* = 0.80, is configs/studies/mono_cpu_g4.1_f089_e07.yaml's 40-cycle run. 32 cycles a
# point, analysed from cycle 16 (at f* = 0.8 the landing-to-landing correlation stayed below -0.5
# only from about cycle 20; its wavelength was there from cycle 10).
# About 30-55 min a point on one CPU core. Results: docs/validation.md section 3.
#   warpdem sweep configs/sweeps/cpu_wavelength_g4.1.yaml --workers 2 --out SWEEP
name: cpu_wavelength_g4.1
base: ../studies/mono_cpu_g4.1_f089_e07.yaml
set:
  time.cycles: 32
  output.checkpoint_every_cycles: 2
axes:
  f_star: [0.6, 0.7, 0.9, 1.0, 1.2]
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 16}
