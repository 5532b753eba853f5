# Issue 15 part 2 on a CPU: the hysteresis of validation.md section C (decreasing Gamma, f/2
# patterns persist down to about 2.2-2.4; they appear at 2.25-2.38 on the way up at f* 0.6-1.4).
# A continuation chain at f* 0.80 in the CPU study layer's 80 d cell: Gamma 3.0 from the lattice,
# then each lower Gamma from the previous point's final state (docs/sweeps.md "Continuation").
# 24 cycles a point, analysed from cycle 12. The chain runs in sequence: about 2.5 h on one CPU core.
#   warpdem sweep configs/sweeps/cpu_gamma_down_f08.yaml --workers 1 --out SWEEP
name: cpu_gamma_down_f08
base: ../studies/mono_cpu_g3_f089_e07.yaml
set:
  time.cycles: 24
  output.checkpoint_every_cycles: 2
axes:
  vibration.gamma: [3.0, 2.6, 2.4, 2.2, 2.0]
chain: {axis: vibration.gamma, direction: down}
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 12}
