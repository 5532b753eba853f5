# Issue 15: is the soft spring (E = 1e6 Pa) of the CPU studies good enough? The Gamma 3, f* 0.80
# study layer (configs/studies/mono_cpu_g3_f089_e07.yaml) in its 50 d cell (12,005 spheres) at
# the paper's stiffness E = 1e8 Pa and at 1e6, both at dt = t_c/20 (so the step is 10x smaller
# at 1e8): pattern, temporal response, wavelength (within 5%?) and take-off phase (within 0.02
# of a period?), with the overlap statistics of both (tools/stiffness_check.py). 16 cycles,
# analysed from cycle 8 (at 1e6 in this cell the pattern is there from cycle 7).
# About 80 min (1e8) and 8 min (1e6) on one CPU core. Results: docs/validation.md section 2.
#   warpdem sweep configs/sweeps/cpu_stiffness_check_g3.yaml --workers 2 --out SWEEP
name: cpu_stiffness_check_g3
base: ../studies/mono_cpu_g3_f089_e07.yaml
set:
  container.size: [0.008, 0.008, 0.02]
  time.cycles: 16
  statistics: true
  output.checkpoint_every_cycles: 1
  output.snapshots_per_cycle: 8        # phase frames: the overlaps through a cycle
  output.observables_per_cycle: 200    # floor contacts every 0.005 T: take-off phases
axes:
  materials.particle.youngs_modulus: [1.0e+8, 1.0e+6]
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 8}
