"""``warpdem analyze RUN_DIR``: the analysis of a run folder, written to ``RUN_DIR/analysis/``.

- ``landings.csv`` and ``analysis.h5`` (group ``landings``): one row per analysed frame (landing
  frames by default; ``--frames phase`` gives phase-resolved rows) with time [s], cycle, drive
  phase / 2 pi, wavelength [m] (and its box-quantised value and uncertainty), vertical
  extension and surface peak-to-valley [m], Q2/Q4/Q6, symmetry label, network metrics
  (nodes, total angles, mean angle [deg], complete cells, mean edges per cell, p_max; NaN, with
  the wavelength, for frames labelled flat or disordered), the label's significance and margin,
  wavelengths across the box (``few_wavelengths`` = 1 below 5), the robust vertical amplitude,
  and (landing frames, also with ``--frames all``) the correlation of the surface with the
  landing 1 and 2 before, on the pattern's scale (``correlation_lag1/2``: about -1 / +1 for an
  f/2 pattern); a landing labelled disordered that inverts against a landing up to two before
  or after it is labelled ``isotropic`` and measured as a pattern; the overlaps of the touching
  pairs (relative to r_i + r_j: mean, 99th percentile, largest) and with the floor, and the
  contacts per particle;
- ``analysis.h5`` group ``segregation`` (runs with several species): per landing frame the
  volume-fraction profiles, species centre-of-mass heights and the Lacey index;
- ``summary.json``: medians over the landings, the temporal response of the phase frames
  (per phase, over successive cycles) and of the landings (landing to landing), and the labels'
  counts; with ``--from-cycle C`` all of these are taken over the frames from drive cycle C on
  (the settled pattern), while the tables keep every frame.
"""

from __future__ import annotations

import csv
import math
import numbers
import warnings
from collections import Counter
from pathlib import Path

import h5py
import numpy as np

from .. import jsonio
from ..h5md import Trajectory
from .amplitude import vertical_amplitude
from .heightfield import height_field
from .overlaps import contact_overlaps
from .pattern import analyze_field
from .segregation import lacey_index_auto, segregation_profile
from .symmetry import FLAT_RMS_D
from .temporal import THRESHOLD, correlation, landing_interval, pattern_smoothing, smoothed, temporal_response

COLUMNS = [
    ("step", "1"), ("time", "s"), ("cycle", "1"), ("phase", "1"), ("wavelength", "m"), ("wavelength_quantised", "m"),
    ("wavelength_uncertainty", "m"), ("vertical_extension", "m"), ("peak_to_valley", "m"), ("q2", "1"),
    ("q4", "1"), ("q6", "1"), ("label", "-"), ("nodes", "1"), ("total_angles", "1"), ("mean_angle", "deg"),
    ("complete_cells", "1"), ("mean_edges_per_cell", "1"), ("p_max", "1"), ("node_coordination", "1"),
    ("lacey_index", "1"),
    # robustness columns (docs/analysis.md): pattern significance, distance to the nearest label
    # threshold, wavelengths across the box and the < 5 flag, the robust vertical amplitude
    ("significance", "1"), ("label_margin", "1"), ("wavelengths_across", "1"), ("few_wavelengths", "1"),
    ("vertical_extension_robust", "m"), ("peak_to_valley_robust", "m"),
    # the surface against the one 1 and 2 analysed frames earlier, on the pattern's scale
    # (warpdem.analysis.temporal): about -1 / +1 at the landings of an f/2 pattern
    ("correlation_lag1", "1"), ("correlation_lag2", "1"),
    # overlaps of the touching pairs relative to r_i + r_j, and with the floor relative to d
    # (warpdem.analysis.overlaps): how soft the spring is in practice
    ("contacts_per_particle", "1"), ("overlap_mean", "1"), ("overlap_p99", "1"), ("overlap_max", "1"),
    ("floor_overlap_max", "1"),
]


def _read(run_dir: Path):
    f = Trajectory(run_dir)  # either layout, SI units; one-line error for a copy without frames/
    info = {
        "diameter": f.diameter,
        "species": f.species,
        "edges": f.edges,
        "periodic": f.periodic[:2],
        "step": f.step,
        "time": f.time,
        "kind": f.kind,
        "phase": f.phase,
    }
    return f, f.positions, info


#: Final values [J] written to summary.json["energy"] for runs with statistics (docs/statistics.md).
ENERGY_SERIES = ("cumulative_input_work", "cumulative_dissipated_work", "cumulative_sliding_work",
                 "cumulative_shear_work", "cumulative_rolling_work", "energy_residual")


def _energy_summary(f):
    """Final cumulative energy terms [J] of a run with statistics; None without statistics."""
    names = set(f.observable_names())
    out = {name: float(f.observable(f"statistics/{name}")[2][-1])
           for name in ENERGY_SERIES if f"statistics/{name}" in names}
    return out or None


def _frequency(f):
    import yaml

    cfg = yaml.safe_load(f.config_yaml)
    return float(cfg["vibration"]["frequency"])


def analyze_frame(position, info, resolution):
    """One frame's row of ``landings.csv`` (without its time and correlation columns), its height
    field and segregation profile."""
    d, s = info["diameter"], info["species"]
    lengths = info["edges"][:2]
    hf = height_field(position, d, lengths, resolution, periodic=info["periodic"])
    amp = vertical_amplitude(position, d, hf)
    row = _pattern_row(hf, d)
    row.update(vertical_extension=amp.extension, peak_to_valley=amp.peak_to_valley,
               vertical_extension_robust=amp.extension_robust, peak_to_valley_robust=amp.peak_to_valley_robust)
    ov = contact_overlaps(position, d, info["edges"], info["periodic"])  # within float32 rounding: not counted
    row.update(contacts_per_particle=ov.contacts_per_particle, overlap_mean=ov.mean, overlap_p99=ov.p99,
               overlap_max=ov.max, floor_overlap_max=ov.floor_max)
    seg = None
    if s.max() > 0:
        seg = segregation_profile(position, d, s, bins=20)
        row["lacey_index"] = lacey_index_auto(position, d, s, lengths)
    else:
        row["lacey_index"] = float("nan")
    return row, hf, seg


def _pattern_row(hf, diameters, subharmonic=False) -> dict:
    """The height field's columns of a row: flat threshold 0.05 of the smallest diameter (as
    before); flat/disordered frames get NaN wavelength and network metrics, so the medians skip them."""
    return analyze_field(hf, flat_rms=FLAT_RMS_D * float(np.min(diameters)), rms=float(hf.z.std()),
                         subharmonic=subharmonic).row()


def analyze_frames(positions, info, *, frequency, resolution=None, frames="landing", energy=None,
                   from_cycle=0.0):
    """Analyse frames given as arrays; returns (rows, segregation profiles, summary).

    ``positions``: indexable by frame, (N, 3) [m] each; ``info``: diameter, species, edges [m],
    periodic (x, y), and per frame step, time [s], kind (0 phase, 1 landing), phase;
    ``frequency`` [Hz]; ``frames``: "landing", "phase" or "all"; ``energy``: the run's final
    cumulative energy terms [J] (or None), copied into the summary; ``from_cycle``: the summary
    (counts, medians, temporal responses) takes the frames from this drive cycle on, the rows are
    every frame.
    """
    from_cycle = check_from_cycle(from_cycle)
    if from_cycle > 0 and not frequency > 0:
        raise ValueError(f"from_cycle {from_cycle:g}: a run without a drive frequency has no cycles")
    if resolution is None:
        resolution = int(math.ceil(info["edges"][0] / float(np.max(info["diameter"]))))
    kind = np.asarray(info["kind"])
    select = {"landing": kind == 1, "phase": kind == 0, "all": np.ones_like(kind, bool)}[frames]
    rows, profiles, fields = [], [], []
    chosen = np.flatnonzero(select)
    for k in chosen:
        row, field, seg = analyze_frame(np.asarray(positions[k], dtype=np.float64), info, resolution)
        cycle = float(info["time"][k] * frequency)
        row.update(step=int(info["step"][k]), time=float(info["time"][k]), cycle=cycle, phase=cycle % 1.0)
        rows.append(row)
        profiles.append(seg)
        fields.append(field)
    for row in rows:  # phase frames: successive ones are at different phases, no temporal meaning
        row.update(correlation_lag1=float("nan"), correlation_lag2=float("nan"))
    landing = [i for i, k in enumerate(chosen) if kind[k] == 1]  # the landing rows, in time order
    sigma = _frame_correlations([rows[i] for i in landing], [fields[i] for i in landing])
    for n, i in enumerate(landing):  # disordered, but inverting against a landing within two: isotropic
        if rows[i]["label"] == "disordered" and _inverts(rows, landing, n):
            rows[i].update(_pattern_row(fields[i], info["diameter"], subharmonic=True))
    settled = from_cycle_on([r["cycle"] for r in rows], from_cycle)
    kept = [r for r, s in zip(rows, settled) if s]
    settled_landings = [i for i in landing if settled[i]]
    landing_response = _sequence_response([fields[i] for i in settled_landings],
                                          sigma if settled_landings == landing else None,
                                          landing_interval([rows[i]["cycle"] for i in settled_landings]))
    temporal = _temporal(positions, info, resolution, frequency, from_cycle)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        medians = {name: float(np.nanmedian([r[name] for r in kept])) if kept else None
                   for name, _ in COLUMNS if name not in ("label", "step", "time", "cycle", "phase")}
    summary = {
        "frames": frames, "from_cycle": from_cycle, "count": len(kept), "frames_before": len(rows) - len(kept),
        "resolution": resolution,
        "labels": dict(Counter(r["label"] for r in kept)),
        "median": medians,
        "units": dict(COLUMNS), "temporal_response_by_phase": temporal,
        "temporal_response_of_landings": landing_response,
        "energy": energy,  # J; W_slide (sliding friction) is a part of W_diss, W_shear (Eq. 17) is not
    }
    return rows, profiles, summary


def check_from_cycle(from_cycle) -> float:
    """``from_cycle`` as a float >= 0 [drive cycles], or a ValueError that says what was given."""
    if isinstance(from_cycle, bool) or not isinstance(from_cycle, numbers.Real) or not from_cycle >= 0 \
            or not math.isfinite(from_cycle):
        raise ValueError(f"from_cycle must be a number of drive cycles >= 0, got {from_cycle!r}")
    return float(from_cycle)


#: A frame counts as from cycle C on when its cycle is >= C less this [cycles]: frames sit within
#: half a time step (1e-4 of a cycle at the coarsest steps in use) of their nominal instant.
CYCLE_TOLERANCE = 1e-3


def from_cycle_on(cycle, from_cycle) -> np.ndarray:
    """Whether frames at drive cycle ``cycle`` (array) count for a summary from ``from_cycle`` on."""
    return np.asarray(cycle, dtype=float) >= from_cycle - CYCLE_TOLERANCE


def run_argument(text: str, from_cycle: float) -> tuple[Path, float]:
    """A command line's ``RUN_DIR`` or ``RUN_DIR@C`` as (folder, from-cycle): C, else ``from_cycle``."""
    if "@" in text:
        folder, cycle = text.rsplit("@", 1)
        return Path(folder), check_from_cycle(float(cycle))
    return Path(text), check_from_cycle(from_cycle)


def run_name(run_dir) -> str:
    """PARENT/RUN for a run folder, SWEEP/POINT for a sweep's point (SWEEP/points/POINT)."""
    run_dir = Path(run_dir)
    parent = run_dir.resolve().parent
    if parent.name == "points":
        parent = parent.parent
    return f"{parent.name}/{run_dir.name}"


def summarize_run(run_dir, *, resolution=None, frames="landing", from_cycle=0.0):
    """:func:`analyze_frames` of a run folder's frames, in memory (nothing is written):
    (rows, segregation profiles, summary)."""
    from_cycle = check_from_cycle(from_cycle)
    f, positions, info = _read(Path(run_dir))
    try:
        return analyze_frames(positions, info, frequency=_frequency(f), resolution=resolution, frames=frames,
                              energy=_energy_summary(f), from_cycle=from_cycle)
    finally:
        f.close()


def analyze_run(run_dir, *, resolution=None, frames="landing", from_cycle=0.0) -> Path:
    """Analyse the frames of a run folder (``frames``: "landing", "phase" or "all"; the summary over
    the frames from drive cycle ``from_cycle`` on) into ``RUN_DIR/analysis/``; returns that folder."""
    run_dir = Path(run_dir)
    out = run_dir / "analysis"
    # before the folder: a broken copy leaves no empty analysis/
    rows, profiles, summary = summarize_run(run_dir, resolution=resolution, frames=frames, from_cycle=from_cycle)
    out.mkdir(exist_ok=True)
    _write_csv(out / "landings.csv", rows)
    with h5py.File(out / "analysis.h5", "w") as h:
        g = h.create_group("landings")
        for name, unit in COLUMNS:
            values = [r[name] for r in rows]
            data = np.array(values, dtype="S16") if name == "label" else np.array(values, dtype=float)
            g.create_dataset(name, data=data).attrs["unit"] = unit
        if any(p is not None for p in profiles):
            sg = h.create_group("segregation")
            sg.create_dataset("z_edges", data=profiles[0].z_edges).attrs["unit"] = "m"
            sg.create_dataset("fraction", data=np.array([p.fraction for p in profiles]))
            sg.create_dataset("com_height", data=np.array([p.com_height for p in profiles])).attrs["unit"] = "m"
    (out / "summary.json").write_text(jsonio.dumps(summary, indent=2))  # NaN -> null: strict JSON
    return out


def _response(fields, sigma=None, cycles_per_frame=1) -> dict:
    """Temporal response of successive height fields, ``cycles_per_frame`` drive cycles apart,
    correlated on their pattern's scale (``sigma`` [cells]: the smoothing, if already known)."""
    if sigma is None:
        sigma = pattern_smoothing(fields)
    r = temporal_response([f.z for f in fields], smooth=sigma, periodic=fields[0].periodic,
                          cycles_per_frame=cycles_per_frame)
    return {"lag1": r.lag1, "lag2": r.lag2, "lag4": r.lag4, "label": r.label, "cycles_per_frame": r.cycles_per_frame}


def _inverts(rows, landing, n) -> bool:
    """Whether landing number ``n`` (``rows[landing[n]]``) correlates at most -THRESHOLD with a
    landing up to two before or after it (NaN, at either end: no)."""
    before = [rows[landing[n]][f"correlation_lag{lag}"] for lag in (1, 2)]
    after = [rows[landing[n + lag]][f"correlation_lag{lag}"] for lag in (1, 2) if n + lag < len(landing)]
    return any(c <= -THRESHOLD for c in before + after)


def _frame_correlations(rows, fields):
    """Fill each row's correlation_lag1/2 (NaN where there is no earlier frame); returns the
    smoothing [cells] it used."""
    sigma = pattern_smoothing(fields) if fields else 0.0
    z = [smoothed(f.z, sigma, f.periodic) for f in fields]
    for i, row in enumerate(rows):
        for lag in (1, 2):
            row[f"correlation_lag{lag}"] = correlation(z[i], z[i - lag]) if i >= lag else float("nan")
    return sigma


def _sequence_response(fields, sigma=None, cycles_per_frame=1):
    """The temporal response of successive frames (``cycles_per_frame`` drive cycles apart), with
    their count (None for fewer than 3)."""
    return {**_response(fields, sigma, cycles_per_frame), "frames": len(fields)} if len(fields) >= 3 else None


def _temporal(positions, info, resolution, frequency, from_cycle=0.0):
    """Temporal response per snapshot phase, over the cycles from ``from_cycle`` on (phase frames only)."""
    result = {}
    settled = from_cycle_on(np.asarray(info["time"], dtype=float) * frequency, from_cycle) if from_cycle > 0 else True
    phase_frames = np.flatnonzero((np.asarray(info["kind"]) == 0) & settled)
    phases = np.round(info["phase"][phase_frames], 3) % 1.0  # snapshot phases are exact to ~dt/T
    for ph in np.unique(phases):
        idx = phase_frames[phases == ph]
        if len(idx) < 3:
            continue
        fields = [height_field(positions[k].astype(np.float64), info["diameter"], info["edges"][:2], resolution,
                               periodic=info["periodic"]) for k in idx]
        result[f"{ph:.4f}"] = {**_response(fields), "cycles": len(idx)}
    return result


def _write_csv(path, rows):
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow([f"{name} [{unit}]" for name, unit in COLUMNS])
        for r in rows:
            writer.writerow([r[name] for name, _ in COLUMNS])
