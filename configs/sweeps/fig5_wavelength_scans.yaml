# The Fig. 5 analogue: wavelength and vertical amplitude against f for the mono layer at the paper's
# three Gamma values (2.9, 4, 6); wavelength_vs_frequency.png fits lambda = c / f per Gamma
# (validation.md section D: roughly c/f, flattening at low f for Gamma 2.9).
# The frequencies span the paper's 20-60 Hz with a margin on both sides.
# Needs GPUs:  warpdem sweep configs/sweeps/fig5_wavelength_scans.yaml --local-gpus 4
name: fig5_wavelength_scans
base: ../paper_mono_g4_f40.yaml
set:
  time.cycles: 20
  output.checkpoint_every_cycles: 2
axes:
  vibration.gamma: [2.9, 4.0, 6.0]
  vibration.frequency: [15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 70.0]
retries: 1
