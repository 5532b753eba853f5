"""Is a softened spring good enough? Issue 15's test, on runs that differ only in stiffness.

    python tools/stiffness_check.py REFERENCE_RUN SOFT_RUN [SOFT_RUN ...] [--from-cycle 10]
        [--airborne 0.05] [--json OUT.json]

REFERENCE_RUN is the stiff run (the paper's E = 1e8 Pa); each SOFT_RUN is compared with it on the
issue's four criteria, all taken from ``--from-cycle`` on:

- the same pattern: the majority label of the landings (as ``warpdem analyze --from-cycle``);
- the same temporal response (landing to landing; not a pass when neither run has one);
- wavelengths (median over the landings) within 5%;
- take-off phases within 0.02 of a drive period: the mean phase (circular) at which the floor
  contacts fall below ``--airborne`` (5%) of their largest count in the window (like the landing
  detector's 5% rule, docs/output.md, but against one peak), for all flights and for alternate
  flights apart (period-doubled flights have two take-off phases), sampled at the run's
  observables rate (``output.observables_per_cycle``): a comparison needs samples at most
  0.01 T apart, since each phase is good to half a sample;

and reports the overlap statistics of each: over the phase frames (``output.snapshots_per_cycle``,
``warpdem.analysis.contact_overlaps``; float32 frames, so overlaps within their rounding are not
counted) the median of each frame's mean overlap, the median 99th percentile and the largest
overlap, relative to r_i + r_j, and the largest floor overlap relative to d; and the run's own
float64 observables ``overlap_mean`` / ``overlap_max`` / ``floor_overlap_max`` where it has them.
Nothing is written into the run folders.
"""

from __future__ import annotations

import argparse
import math
from collections import Counter
from pathlib import Path

import numpy as np

from warpdem import jsonio
from warpdem.analysis.overlaps import contact_overlaps
from warpdem.analysis.run import summarize_run
from warpdem.config import load_config
from warpdem.h5md import Trajectory
from warpdem.inelastic_ball import flights_from_series
from warpdem.sweep.results import majority

WAVELENGTH_TOLERANCE = 0.05  # relative (issue 15)
TAKEOFF_TOLERANCE = 0.02  # drive periods (issue 15)
ENGINE_OVERLAPS = ("overlap_mean", "overlap_max", "floor_overlap_max")


def circular(phases) -> tuple[float, float]:
    """Circular mean [periods, in [0, 1)] and spread (circular standard deviation [periods]) of
    ``phases`` [periods]; NaN for none (the spread: for fewer than two)."""
    phases = np.asarray(phases, float)
    if not len(phases):
        return math.nan, math.nan
    m = np.mean(np.exp(2j * math.pi * phases))
    mean = float(np.angle(m) / (2 * math.pi)) % 1.0
    spread = float(np.sqrt(-2 * np.log(min(abs(m), 1.0))) / (2 * math.pi)) if len(phases) > 1 else math.nan
    return mean, spread


def measure(run_dir: Path, from_cycle: float, airborne: float) -> dict:
    """One run's pattern, take-off phases and overlaps from ``from_cycle`` on."""
    config = load_config(run_dir / "config.yaml")
    f = config.vibration.frequency
    _, _, summary = summarize_run(run_dir, from_cycle=from_cycle)
    labels = summary.get("labels") or {}
    response = summary.get("temporal_response_of_landings") or {}
    traj = Trajectory(run_dir)
    try:
        steps, t, contacts, _ = traj.observable("floor_contacts")
        t, contacts = np.asarray(t, float), np.asarray(contacts, float)
        dt = float((t[-1] - t[0]) / (int(steps[-1]) - int(steps[0])))
        sampling = float(np.median(np.diff(t)) * f)  # drive periods between floor-contact samples
        keep = t * f >= from_cycle
        if keep.sum() < 2:
            raise SystemExit(f"{run_dir}: no floor-contact samples from cycle {from_cycle:g} on "
                             f"(the run ends at cycle {t[-1] * f:.2f})")
        flights = flights_from_series(t[keep], contacts[keep] < airborne * contacts[keep].max(), 1.0 / f,
                                      drive_phase=config.vibration.phase)
        names = set(traj.observable_names())
        engine = {name: np.asarray(traj.observable(name)[2], float)[keep] if name in names else np.full(1, np.nan)
                  for name in ENGINE_OVERLAPS}
        phase_frames = [k for k in range(traj.n_frames) if int(traj.kind[k]) == 0 and traj.time[k] * f >= from_cycle]
        overlaps = [contact_overlaps(traj.positions[k], traj.diameter, traj.edges, traj.periodic) for k in phase_frames]
    finally:
        traj.close()
    takeoff = np.asarray(flights.takeoff) / (2 * math.pi)  # drive periods, mod 1
    mean_phase, spread = circular(takeoff)
    branches = sorted(circular(takeoff[k::2])[0] for k in (0, 1)) if len(takeoff) > 1 else [mean_phase] * 2

    def over(name, how):
        values = [getattr(o, name) for o in overlaps if np.isfinite(getattr(o, name))]
        return float(how(values)) if values else math.nan

    return {
        "run": run_dir.name, "youngs_modulus": config.particle_material.youngs_modulus, "dt": dt,
        "frequency": f, "gamma": config.vibration.gamma(config.gravity),
        "landings": summary.get("count"), "label": majority(labels, "none"), "labels": labels,
        "temporal": response.get("label", "none"), "lag1": response.get("lag1"), "lag2": response.get("lag2"),
        "wavelength": (summary.get("median") or {}).get("wavelength"),
        "takeoffs": int(len(takeoff)), "sampling": sampling, "takeoff_phase": mean_phase, "takeoff_spread": spread,
        "takeoff_branches": branches, "flight": float(np.mean(flights.duration)) if len(takeoff) else math.nan,
        "phase_frames": len(overlaps), "contacts_per_particle_median": over("contacts_per_particle", np.median),
        "overlap_mean_median": over("mean", np.median), "overlap_p99_median": over("p99", np.median),
        "overlap_max": over("max", np.max), "floor_overlap_max": over("floor_max", np.max),
        "frame_overlap_noise": over("noise", np.max),
        "engine_overlap_mean_median": _finite(np.nanmedian, engine["overlap_mean"]),
        "engine_overlap_max": _finite(np.nanmax, engine["overlap_max"]),
        "engine_floor_overlap_max": _finite(np.nanmax, engine["floor_overlap_max"]),
    }


def compare(ref: dict, soft: dict) -> dict:
    """The issue's four criteria for ``soft`` against ``ref``: {name: (value, passed)}."""
    rel = abs(soft["wavelength"] / ref["wavelength"] - 1) if ref["wavelength"] and soft["wavelength"] else math.nan
    pairs = [(soft["takeoff_phase"], ref["takeoff_phase"])]
    pairs += list(zip(soft.get("takeoff_branches", []), ref.get("takeoff_branches", [])))
    dphase = max(_phase_gap(a, b) for a, b in pairs)
    resolved = max(soft["sampling"], ref["sampling"]) <= TAKEOFF_TOLERANCE / 2  # a difference: good to one sample
    if math.isnan(ref["takeoff_phase"]) and math.isnan(soft["takeoff_phase"]):
        takeoff = ("neither leaves the floor", True)
    else:
        takeoff = (f"{dphase:.4f} T" + ("" if resolved else " (unresolved: sampled every "
                                         f"{max(soft['sampling'], ref['sampling']):.3g} T)"),
                   bool(resolved and dphase <= TAKEOFF_TOLERANCE))
    measured = ref["temporal"] != "none" or soft["temporal"] != "none"
    return {"same pattern": (f"{soft['label']} / {ref['label']}", soft["label"] == ref["label"]),
            "same temporal response": (f"{soft['temporal']} / {ref['temporal']}"
                                       + ("" if measured else " (neither has one)"),
                                       measured and soft["temporal"] == ref["temporal"]),
            "wavelength within 5%": (f"{rel:.3f}", bool(rel <= WAVELENGTH_TOLERANCE)),
            "take-off within 0.02 T": takeoff}


def _phase_gap(a, b) -> float:
    """|a - b| on the circle [periods] (NaN if either is NaN, which fails the comparison)."""
    return abs((a - b + 0.5) % 1.0 - 0.5)


def _finite(how, values) -> float:
    values = np.asarray(values, float)
    return float(how(values)) if np.isfinite(values).any() else math.nan


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("reference", type=Path, help="the stiff run")
    p.add_argument("soft", type=Path, nargs="+", help="runs with a softer spring")
    p.add_argument("--from-cycle", type=float, default=10.0)
    p.add_argument("--airborne", type=float, default=0.05, help="off the floor below this fraction of the peak contacts")
    p.add_argument("--json", type=Path, help="write every measure and verdict")
    args = p.parse_args(argv)
    runs = [measure(r, args.from_cycle, args.airborne) for r in [args.reference, *args.soft]]
    keys = ["youngs_modulus", "dt", "landings", "label", "temporal", "lag1", "lag2", "wavelength", "takeoffs",
            "sampling", "takeoff_phase", "takeoff_spread", "takeoff_branches", "flight", "phase_frames",
            "contacts_per_particle_median", "overlap_mean_median", "overlap_p99_median", "overlap_max",
            "floor_overlap_max", "frame_overlap_noise", "engine_overlap_mean_median", "engine_overlap_max",
            "engine_floor_overlap_max"]
    print(f"{'':30s}" + "".join(f"{r['run'][:22]:>24s}" for r in runs))
    for k in keys:
        print(f"{k:30s}" + "".join(f"{_fmt(r[k]):>24s}" for r in runs))
    for r in runs:
        print(f"{r['run']}: labels {dict(Counter(r['labels']).most_common())}")
    verdicts = {}
    for soft in runs[1:]:
        verdicts[soft["run"]] = compare(runs[0], soft)
        for name, (value, ok) in verdicts[soft["run"]].items():
            print(f"{soft['run']} against {runs[0]['run']}: {name}: {value} -> {'yes' if ok else 'NO'}")
    if args.json:
        args.json.write_text(jsonio.dumps({"from_cycle": args.from_cycle, "airborne": args.airborne, "runs": runs,
                                           "verdicts": verdicts}, indent=2), encoding="utf-8")
    return 0


def _fmt(v):
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    if isinstance(v, list):
        return "/".join(_fmt(x) for x in v)
    return str(v)


if __name__ == "__main__":
    raise SystemExit(main())
