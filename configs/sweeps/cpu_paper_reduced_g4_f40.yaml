# Issue 15 part 4, reduced to fit a CPU: the paper's mono, binary and ternary layers at Gamma 4,
# 40 Hz (configs/paper_*_g4_f40.yaml: same grains, layer recipes, restitution and friction) in a
# periodic 4.032 x 4.032 mm cell (25.2 large diameters, not the paper's walled 2 x 2 cm: 25 spheres
# of 0.16 mm and 50 of 0.08 mm a row, 1.008 d apart, the paper's 124 and 249 a row in 2 cm to
# 0.4%; 33 of 0.12 mm at 1.018 d against 1.004; 4,375 / 13,125 / 12,642 spheres), with the soft
# spring of the CPU studies (E = 1e6 Pa, dt = t_c/20) and statistics on, for 10 cycles: the
# collision-frequency and dissipated-power peaks relative to mono (the paper's Figs. 22-24) and
# the segregation profiles. The cell holds about one hexagon wavelength, so it says nothing about
# patterns. About 10 min (mono) and 40 min (binary, ternary) a point, two at a time on 2 cores.
# Results: docs/validation.md section 4.
#   warpdem sweep configs/sweeps/cpu_paper_reduced_g4_f40.yaml --workers 2 --out SWEEP
name: cpu_paper_reduced_g4_f40
base: ../paper_mono_g4_f40.yaml
set:
  container.size: [0.004032, 0.004032, 0.02]
  container.periodic: [true, true]
  container.lid: false
  materials.particle.youngs_modulus: 1.0e+6
  time.dt_fraction: 0.05
  time.cycles: 10
  output.checkpoint_every_cycles: 2
points:
  - {folder: mono, particles.layers: [{diameter: 1.6e-4, count: 7, species: 0}]}
  - {folder: binary, particles.layers: [{diameter: 1.6e-4, count: 5, species: 0},
                                        {diameter: 8.0e-5, count: 4, species: 1}]}
  - {folder: ternary, particles.layers: [{diameter: 1.6e-4, count: 3, species: 0},
                                         {diameter: 1.2e-4, count: 3, species: 2},
                                         {diameter: 8.0e-5, count: 3, species: 1}]}
retries: 1
device: cpu
analysis: {frames: landing, from_cycle: 4}
