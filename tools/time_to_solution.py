"""GPU time of the paper's nine cases (configs/paper_*.yaml) at a number of drive cycles, from measured rates.

    python tools/time_to_solution.py --rate mono=5.0e8 --rate binary=8.05e8            # rates by hand
    python tools/time_to_solution.py --bench bench_new.json --cycles 30                # from `warpdem bench --json`

Each case's particle count and time step come from the config alone (``warpdem.budget.estimate``,
the same numbers `warpdem check` prints); its rate is the measured particle-steps/s of the layer
kind it is (mono, binary; ternary takes the binary rate unless ``--rate ternary=...`` is given,
since no ternary bench case exists). Prints a Markdown table: particles, steps a cycle, rate,
hours for the cycles asked, and the total.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from warpdem.budget import estimate
from warpdem.config import load_config

ROOT = Path(__file__).resolve().parents[1]


def kind_of(name: str) -> str:
    """mono / binary / ternary from a paper config's name (paper_<kind>_g..._f...)."""
    return name.split("_")[1]


def rates_from_bench(path) -> dict[str, float]:
    """{mono, binary: particle-steps/s} of the "graph" rows of a `warpdem bench --json` file."""
    rows = json.loads(Path(path).read_text())
    rows = rows["rows"] if isinstance(rows, dict) else rows
    return {r["case"]: r["particle_steps_per_s"] for r in rows if r.get("variant", "graph") == "graph"
            and r["case"] in ("mono", "binary")}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bench", help="a `warpdem bench --json` file with mono and binary rows")
    parser.add_argument("--rate", action="append", default=[], metavar="KIND=RATE",
                        help="particle-steps/s of mono, binary or ternary (overrides --bench)")
    parser.add_argument("--cycles", type=float, default=30.0)
    args = parser.parse_args(argv)
    rates = rates_from_bench(args.bench) if args.bench else {}
    for item in args.rate:
        kind, value = item.split("=", 1)
        rates[kind.strip()] = float(value)
    rates.setdefault("ternary", rates.get("binary"))
    print(f"| case | particles | steps a cycle | rate (particle-steps/s) | hours for {args.cycles:g} cycles |")
    print("|---|---|---|---|---|")
    total = 0.0
    for path in sorted((ROOT / "configs").glob("paper_*.yaml")):
        config = load_config(path)
        est = estimate(config)
        per_cycle = config.vibration.period / est.dt
        rate = rates.get(kind_of(config.name))
        if rate is None:
            print(f"| {config.name} | {est.particles:,} | {per_cycle:.3g} | no rate | - |")
            continue
        hours = est.particles * per_cycle * args.cycles / rate / 3600.0
        total += hours
        print(f"| {config.name} | {est.particles:,} | {per_cycle:.3g} | {rate:.3g} | {hours:.1f} |")
    print(f"| **total** | | | | **{total:.1f}** |")


if __name__ == "__main__":
    main()
