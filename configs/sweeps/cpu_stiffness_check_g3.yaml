# Issue 15: is the soft spring (E = 1e6 Pa) of the CPU studies good enough? The Gamma 3, f* 0.80
# study layer (configs/studies/mono_cpu_g3_f089_e07.yaml) in its 50 d cell (12,005 spheres) at
# the paper's stiffness E = 1e8 Pa, at 1e7 and at 1e6, all at dt = t_c/20 (so the step is 10x
# smaller at 1e8, 3.2x at 1e7): pattern, temporal response, wavelength (within 5%?) and take-off
# phase (within 0.02 of a period?), with the overlap statistics (tools/stiffness_check.py, one
# pair at a time). E = 1e7 shows how the take-off phase converges with the stiffness. 16 cycles,
# analysed from cycle 8 (at 1e6 in this cell the pattern is there from cycle 7).
# About 80 min (1e8; 2 h 45 min on a shared core), 25 min (1e7) and 8 min (1e6) on one CPU core.
# Results: docs/validation.md section 2.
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
  materials.particle.youngs_modulus: [1.0e+8, 1.0e+7, 1.0e+6]
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 8}
