# Issue 15 part 2 on a CPU: the other half of the hysteresis test of validation.md section C. The
# decreasing chain (cpu_gamma_down_f08.yaml) keeps its f/2 pattern down to Gamma 2.4 and loses it
# by 2.2; the experiments' patterns appear at 2.25-2.38 on the way up. These two points start from
# the flat lattice instead, at the same f* 0.80 in the same 80 d cell: a pattern at 2.4 that forms
# only on the way down would be the hysteresis. 32 cycles a point (the Gamma 3 study's pattern had
# formed by cycle 16), analysed from cycle 16. About 45 min a point on one CPU core.
#   warpdem sweep configs/sweeps/cpu_gamma_up_f08.yaml --workers 1 --out SWEEP
name: cpu_gamma_up_f08
base: ../studies/mono_cpu_g3_f089_e07.yaml
set:
  time.cycles: 32
  output.checkpoint_every_cycles: 2
axes:
  vibration.gamma: [2.4, 2.2]
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 16}
