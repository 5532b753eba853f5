# Issue 15 part 5: is the stretching of the reduced 20 Hz mixtures (cpu_paper_reduced_other.yaml,
# E = 1e6 Pa) the soft spring's? The same binary and ternary layers, cell and drive (Gamma 2.9,
# 20 Hz), with a spring 10x stiffer (E = 1e7 Pa, dt = t_c/20 as there: 3.2x the steps), for
# 7 cycles: the E = 1e6 layers' share of spheres above 3 layer depths at the landings grows from
# 15% at cycle 5 to 50% at cycle 6.8. The two mixtures together take about 2 h on 2 cores; the mono
# layer (added after them, as the reference at the same stiffness; twice the step) about 20 min.
#   warpdem sweep configs/sweeps/cpu_paper_reduced_g2.9_f20_stiff.yaml --workers 2 --out SWEEP
# Results: docs/validation.md section 5.
name: cpu_paper_reduced_g2.9_f20_stiff
base: ../paper_mono_g4_f40.yaml
set:
  container.size: [0.004032, 0.004032, 0.02]
  container.periodic: [true, true]
  container.lid: false
  materials.particle.youngs_modulus: 1.0e+7
  time.dt_fraction: 0.05
  output.checkpoint_every_cycles: 1
  vibration.gamma: 2.9
  vibration.frequency: 20.0
  time.cycles: 7
points:
  - {folder: binary_g2.9_f20_e1e7,
     particles.layers: [{diameter: 1.6e-4, count: 5, species: 0}, {diameter: 8.0e-5, count: 4, species: 1}]}
  - {folder: ternary_g2.9_f20_e1e7,
     particles.layers: [{diameter: 1.6e-4, count: 3, species: 0}, {diameter: 1.2e-4, count: 3, species: 2},
                        {diameter: 8.0e-5, count: 3, species: 1}]}
  - {folder: mono_g2.9_f20_e1e7, particles.layers: [{diameter: 1.6e-4, count: 7, species: 0}]}
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 4}
