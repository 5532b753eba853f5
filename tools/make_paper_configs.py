"""Write configs/paper_<layer>_g<Gamma>_f<f>.yaml: the paper's nine cases (Tables 1-4, Sections 3.1-3.3).

    python tools/make_paper_configs.py

Ternary stacking order (the paper gives none): large (0.16 mm) at the bottom, then medium
(0.12 mm), then small (0.08 mm), three lattice layers each. Species: 0 = d1 0.16 mm,
1 = d2 0.08 mm, 2 = d3 0.12 mm (the paper's numbering).
"""

from pathlib import Path

D1, D2, D3 = 1.6e-4, 8.0e-5, 1.2e-4
LAYERS = {
    "mono": [(D1, 7, 0)],
    "binary": [(D1, 5, 0), (D2, 4, 1)],
    "ternary": [(D1, 3, 0), (D3, 3, 2), (D2, 3, 1)],
}
CASES = [(2.9, 20.0), (4.0, 40.0), (6.0, 60.0)]

TEMPLATE = """\
# The paper's {layer} layer at Gamma {gamma:g}, f {f:g} Hz (Watson et al. 2024, Tables 1-4).
# Needs a GPU: warpdem run {path} --device cuda:0
name: paper_{layer}_g{gamma:g}_f{f:g}
device: cuda:0
statistics: true
container:
  size: [0.02, 0.02, 0.12]     # [m], walls on all sides and a lid at 12 cm
  periodic: [false, false]
  lid: true
vibration:
  gamma: {gamma}
  frequency: {f}               # [Hz]
  phase: 0.0
  ramp_cycles: 0.0
gravity: 9.81
materials:
  particle: {{density: 8770.0, youngs_modulus: 1.0e+8, poisson_ratio: 0.3}}    # bronze, Table 1
  wall: {{density: 7850.0, youngs_modulus: 1.0e+11, poisson_ratio: 0.3}}       # steel, Table 3
interactions:
  particle_particle: {{model: hysteretic, restitution: 0.9, static_friction: 0.5, dynamic_friction: 0.45,
                      tangential_stiffness_ratio: 1.0}}                        # Table 2
  particle_wall: {{model: hysteretic, restitution: 0.9, static_friction: 0.6, dynamic_friction: 0.55,
                  tangential_stiffness_ratio: 1.0}}                            # Table 4
particles:
  layers:
{layers}
  delta: 0.002
  jitter: 0.0005
  seed: 1
time:
  dt_fraction: 0.02
  cycles: 30
  settle_time: 0.0
output:
  snapshots_per_cycle: 8
  snapshot_every_cycles: 1
  landing_snapshots: true
  observables_per_cycle: 64
  compression: gzip
  checkpoint_every_cycles: 5
"""

root = Path(__file__).resolve().parents[1] / "configs"
for layer, spec in LAYERS.items():
    for gamma, f in CASES:
        path = f"configs/paper_{layer}_g{gamma:g}_f{f:g}.yaml"
        lines = "\n".join(f"    - {{diameter: {d}, count: {n}, species: {s}}}" for d, n, s in spec)
        (root / Path(path).name).write_text(TEMPLATE.format(layer=layer, gamma=gamma, f=f, path=path, layers=lines))
        print(path)
