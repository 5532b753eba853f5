# Issue 15 part 2 on a CPU: the spread of labels over seeds. Three points of the reduced map again
# with another lattice jitter (seed 2; the studies and scans ran with seed 1): Gamma 3 and 4.1 at
# f* 0.80 and Gamma 3 at f* 1.0, in the CPU study layer's 80 d cell (configs/studies/
# mono_cpu_g3_f089_e07.yaml). 32 cycles a point, analysed from cycle 16.
# About 40-55 min a point on one CPU core. Results: docs/validation.md section 2.
#   warpdem sweep configs/sweeps/cpu_seeds_f08.yaml --workers 2 --out SWEEP
name: cpu_seeds_f08
base: ../studies/mono_cpu_g3_f089_e07.yaml
set:
  time.cycles: 32
  output.checkpoint_every_cycles: 2
points:
  - {vibration.gamma: 3.0, f_star: 0.8}
  - {vibration.gamma: 4.1, f_star: 0.8}
  - {vibration.gamma: 3.0, f_star: 1.0}
seeds: [2]
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 16}
