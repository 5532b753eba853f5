# The mono layer's pattern map in the (f*, Gamma) plane: the Fig. 3 analogue of Watson et al. (2024)
# and of Bizon et al. (1998) (validation.md section C: the boundaries drawn on pattern_map.png).
# 5 x 11 = 55 points of the paper's mono layer (N = 7 spheres of 0.16 mm, h = 1.12 mm, 2 x 2 cm):
# f* = f sqrt(h/g) from 0.2 to 1.0 (f = 18.7 to 93.6 Hz), Gamma 2 to 7 in steps of 0.5.
# Needs GPUs:  warpdem sweep configs/sweeps/mono_pattern_map.yaml --local-gpus 4
# (about 20 cycles x 70 s at 40 Hz on one H100 per point: some 10-20 GPU-hours in all).
name: mono_pattern_map
base: ../paper_mono_g4_f40.yaml
set:
  time.cycles: 20                  # the first 5-10 cycles are the transient; analysis uses every landing
  output.checkpoint_every_cycles: 2
axes:
  f_star: {start: 0.2, stop: 1.0, num: 5}
  vibration.gamma: {start: 2.0, stop: 7.0, step: 0.5}
retries: 1
