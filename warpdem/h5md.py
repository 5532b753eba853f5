"""Crash-safe H5MD 1.1 trajectory output, and the one reader of it that warpdem uses.

Frames are appended to segment files ``frames/segment_NNNN.h5`` (one dataset per frame and
field, ``<field>/<frame:06d>``); a segment is closed at every checkpoint, *before* the checkpoint
is written, and ``trajectory.h5md`` (the H5MD file users open) is rewritten *after* it,
atomically (temporary file + rename), with HDF5 virtual datasets that stitch the closed segments
together. ``trajectory.xdmf`` beside it (ParaView) is rewritten with it. A run killed at any
moment therefore leaves ``trajectory.h5md`` complete and at most one checkpoint behind
``checkpoint.npz``, never ahead of it: it references closed segments only, which resume keeps.
The open segment holds frames newer than the last checkpoint and is discarded on resume, so no
frame appears twice.

Layout of ``trajectory.h5md`` (layout version 2; every dimensionful dataset carries an H5MD
``unit`` string)::

    /                           attribute warpdem_layout = 2
    /h5md                       version [1, 1]; creator (name, version); author
    /particles/all              attribute frame = "container"
        box                     dimension 3, boundary [x, y, z] ("periodic" / "none")
            edges/{step,time,value (T, 3) [nm]}      time series (MDAnalysis reads it per frame)
        position/{step,time,value (T, N, 3) [nm]}
        velocity/..., angular_velocity/...   (if output.velocities) [m s-1], [rad s-1]
        diameter (N,) [nm], species (N,)
    /observables/frame_kind/{step,time,value (T,)}   0 = phase snapshot, 1 = landing snapshot
    /observables/frame_phase/{step,time,value (T,)}  drive phase / 2 pi in [0, 1)
    /observables/<name>/{step,time,value}    time series (container displacement, energies, ...) [SI]
    /parameters                 attribute config_yaml: the fully resolved configuration
    /xdmf/connectivity (N, 1)   vertex list for trajectory.xdmf

Lengths under ``/particles/all`` are in nm because MDAnalysis's H5MD reader (2.11) converts nm,
Angstrom, pm and fm but not m; everything else is SI. :class:`Trajectory` reads both this layout
and layout 1 (``trajectory.h5``: frame_kind/frame_phase under /particles/all, lengths in m, fixed
box edges) and returns SI values. Frame arrays are float32 (positions resolve 2e-9 m at 2 cm);
checkpoints keep float64.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from ._version import __version__
from .errors import WarpdemError

TRAJECTORY_NAME = "trajectory.h5md"
LEGACY_TRAJECTORY_NAME = "trajectory.h5"  # layout 1, written before warpdem_layout existed
XDMF_NAME = "trajectory.xdmf"
LAYOUT_VERSION = 2
SEGMENT_FORMAT = 2  # 1: one (F, N, 3) dataset per field, SI; 2: one (N, 3) dataset per frame, FRAME_FIELDS units
FRAME_FIELDS = {"position": "nm", "velocity": "m s-1", "angular_velocity": "rad s-1"}
_TO_FILE = {"position": 1e9}  # SI value * factor = stored value
LENGTH_UNIT = "nm"
PHASE, LANDING = 0, 1
PER_FRAME_OBSERVABLES = ("frame_kind", "frame_phase")

# H5MD unit strings warpdem writes or wrote, and their factor to SI
_SI = {"m": 1.0, "nm": 1e-9, "um": 1e-6, "mm": 1e-3, "Angstrom": 1e-10, "A": 1e-10, "m s-1": 1.0,
       "nm s-1": 1e-9, "rad s-1": 1.0, "s": 1.0, "1": 1.0, "": 1.0}


class TrajectoryError(WarpdemError, OSError):
    """A trajectory file is missing, unreadable or incomplete (segment files not beside it)."""


class TrajectoryWriter:
    """Writes frames into segments and publishes them in ``trajectory.h5md`` (and ``trajectory.xdmf``).

    The driver calls :meth:`close_segment` before it writes a checkpoint and :meth:`publish`
    after it (:meth:`commit` does both), so that the published trajectory is never ahead of the
    checkpoint.

    Args:
        run_dir: the run folder.
        diameter, species: per-particle arrays, shape (N,); diameter [m].
        box_edges: [m], shape (3,); periodic: (bool, bool, bool).
        config_yaml: resolved configuration as YAML text.
        compression: "gzip", "lzf" or "none"; velocities: also write velocity and spin.
    """

    def __init__(self, run_dir, *, diameter, species, box_edges, periodic, config_yaml, compression="gzip",
                 velocities=False):
        self.run_dir = Path(run_dir)
        self.frames_dir = self.run_dir / "frames"
        self.frames_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.run_dir / TRAJECTORY_NAME
        self.xdmf_path = self.run_dir / XDMF_NAME
        self.index_path = self.frames_dir / "index.json"
        self.diameter = np.asarray(diameter, dtype=np.float64)
        self.species = np.asarray(species, dtype=np.int32)
        self.n = len(self.diameter)
        self.box_edges = np.asarray(box_edges, dtype=np.float64)
        self.periodic = tuple(bool(p) for p in periodic)
        self.config_yaml = config_yaml
        self.compression = None if compression == "none" else compression
        self.fields = list(FRAME_FIELDS) if velocities else ["position"]
        self.segments: list[dict] = []  # closed: {"file", "frames", "step", "time", "kind", "phase"}
        self._active = None
        self._active_meta = None
        if self.index_path.exists():
            try:
                index = json.loads(self.index_path.read_text())
                self.segments = index["segments"]
            except (ValueError, KeyError, TypeError, UnicodeDecodeError):
                raise TrajectoryError(f"{self.index_path} is damaged (not the segment index warpdem writes); "
                                      f"the run folder's frames cannot be resumed") from None
            if index.get("format", 1) < SEGMENT_FORMAT:
                self._migrate_segments()

    # ------------------------------------------------------------ frames
    def write_frame(self, *, step: int, time: float, kind: int, phase: float, **arrays):
        """Append one frame to the open segment; SI arrays of shape (N, 3) for the configured fields."""
        if self._active is None:
            self._open_segment()
        f, meta = self._active, self._active_meta
        k = len(meta["step"])
        for name in self.fields:
            _write_frame_dataset(f[name], k, np.asarray(arrays[name], dtype=np.float64) * _TO_FILE.get(name, 1.0),
                                 self.compression)
        meta["step"].append(int(step))
        meta["time"].append(float(time))
        meta["kind"].append(int(kind))
        meta["phase"].append(float(phase))
        f.flush()

    def _open_segment(self):
        name = f"segment_{len(self.segments):04d}.h5"
        path = self.frames_dir / name
        if path.exists():
            path.unlink()  # left by a killed run after its last checkpoint
        f = h5py.File(path, "w")
        f.attrs["format"] = SEGMENT_FORMAT
        for field in self.fields:
            f.create_group(field).attrs["unit"] = FRAME_FIELDS[field]
        self._active = f
        self._active_meta = {"file": name, "fields": list(self.fields), "step": [], "time": [], "kind": [], "phase": []}

    # ------------------------------------------------------------ commit
    def close_segment(self):
        """Close the open segment and atomically rewrite the segment index (before a checkpoint)."""
        if self._active is not None:
            self._active.close()
            meta = self._active_meta
            meta["frames"] = len(meta["step"])
            if meta["frames"]:
                self.segments.append(meta)
            else:
                (self.frames_dir / meta["file"]).unlink()
            self._active = self._active_meta = None
        atomic_write_text(self.index_path, json.dumps({"format": SEGMENT_FORMAT, "segments": self.segments}))

    def publish(self, observables: dict | None = None):
        """Atomically rewrite trajectory.h5md and trajectory.xdmf over the closed segments (after a checkpoint).

        ``observables``: name -> (step array, time array, value array, unit).
        """
        # a segment written before output.velocities was switched on (resume) lacks velocities: None
        sources = {field: [(f"frames/{seg['file']}", f"{field}/{j:06d}") if field in seg.get("fields", FRAME_FIELDS)
                           else None for seg in self.segments for j in range(seg["frames"])] for field in self.fields}
        frames = _frame_table(self.segments)
        tmp = self.path.with_name(self.path.name + ".tmp")
        with h5py.File(tmp, "w") as f:
            write_master(f, n=self.n, diameter=self.diameter, species=self.species, box_edges=self.box_edges,
                         periodic=self.periodic, config_yaml=self.config_yaml, frames=frames, sources=sources,
                         observables=observables or {})
        os.replace(tmp, self.path)
        from .xdmf import write_xdmf

        write_xdmf(self.xdmf_path, n=self.n, times=frames["time"], sources=sources, master=self.path.name)
        legacy = self.run_dir / LEGACY_TRAJECTORY_NAME
        if legacy.exists():  # a layout-1 run resumed: its old master references migrated segments
            legacy.unlink()

    def commit(self, observables: dict | None = None):
        """:meth:`close_segment` then :meth:`publish`."""
        self.close_segment()
        self.publish(observables)

    # ------------------------------------------------------------ resume
    def discard_uncommitted(self, keep_segments: int):
        """Drop segments beyond the first ``keep_segments`` (frames newer than the checkpoint)."""
        for seg in self.segments[keep_segments:]:
            (self.frames_dir / seg["file"]).unlink(missing_ok=True)
        self.segments = self.segments[:keep_segments]
        for stray in self.frames_dir.glob("segment_*.h5"):
            if stray.name not in {seg["file"] for seg in self.segments}:
                stray.unlink()

    def _migrate_segments(self):
        """Rewrite segment-format-1 files (a run started by warpdem < layout 2) in the current format."""
        for seg in self.segments:
            path = self.frames_dir / seg["file"]
            tmp = path.with_name(path.name + ".tmp")
            with h5py.File(path, "r") as old, h5py.File(tmp, "w") as new:
                new.attrs["format"] = SEGMENT_FORMAT
                seg["fields"] = [field for field in FRAME_FIELDS if field in old]
                for field in seg["fields"]:
                    group = new.create_group(field)
                    group.attrs["unit"] = FRAME_FIELDS[field]
                    data = old[field][()]
                    for k in range(seg["frames"]):
                        _write_frame_dataset(group, k, data[k].astype(np.float64) * _TO_FILE.get(field, 1.0),
                                             self.compression)
            os.replace(tmp, path)
        atomic_write_text(self.index_path, json.dumps({"format": SEGMENT_FORMAT, "segments": self.segments}))

    def close(self):
        if self._active is not None:
            self._active.close()
            self._active = None


# ---------------------------------------------------------------- writing helpers
def _write_frame_dataset(group, k, values, compression):
    group.create_dataset(f"{k:06d}", data=np.asarray(values, dtype=np.float32), compression=compression)


def _frame_table(segments):
    def cat(key, dtype):
        return np.array([v for seg in segments for v in seg[key]], dtype=dtype)

    return {"step": cat("step", np.int64), "time": cat("time", np.float64), "kind": cat("kind", np.int8),
            "phase": cat("phase", np.float64)}


def write_master(f, *, n, diameter, species, box_edges, periodic, config_yaml, frames, sources, observables):
    """Write the layout-2 H5MD structure into the open file ``f``.

    ``diameter``, ``box_edges`` [m]; ``frames``: step, time, kind, phase arrays (T,);
    ``sources``: field -> T (file, dataset) pairs of (N, 3) frame datasets, file "." for this file
    (None: the frame lacks this field, read as NaN).
    """
    f.attrs["warpdem_layout"] = LAYOUT_VERSION
    h5md = f.create_group("h5md")
    h5md.attrs["version"] = np.array([1, 1], dtype=np.int32)
    creator = h5md.create_group("creator")
    creator.attrs["name"] = "warpdem"
    creator.attrs["version"] = __version__
    h5md.create_group("author").attrs["name"] = "warpdem user"
    group = f.create_group("particles/all")
    group.attrs["frame"] = "container"
    steps, times = frames["step"], frames["time"]
    total = len(steps)
    position = None
    for field, refs in sources.items():
        g = group.create_group(field)
        if position is None:
            position = g
            _step_time(g, steps, times)
        else:
            _link_step_time(g, position)
        layout = h5py.VirtualLayout(shape=(total, n, 3), dtype=np.float32)
        for k, ref in enumerate(refs):
            if ref is not None:
                layout[k] = h5py.VirtualSource(ref[0], ref[1], shape=(n, 3))
        g.create_virtual_dataset("value", layout, fillvalue=np.nan).attrs["unit"] = FRAME_FIELDS[field]
    box = group.create_group("box")
    box.attrs["dimension"] = 3
    box.attrs["boundary"] = np.array(["periodic" if p else "none" for p in periodic], dtype="S8")
    edges = box.create_group("edges")
    _link_step_time(edges, position)
    scale = _TO_FILE["position"]
    edges.create_dataset("value", data=np.tile(np.asarray(box_edges, np.float64) * scale, (total, 1)).reshape(total, 3)
                         ).attrs["unit"] = LENGTH_UNIT
    group.create_dataset("diameter", data=np.asarray(diameter, np.float64) * scale).attrs["unit"] = LENGTH_UNIT
    group.create_dataset("species", data=np.asarray(species, np.int32))
    obs = f.create_group("observables")
    for name, key, dtype in (("frame_kind", "kind", np.int8), ("frame_phase", "phase", np.float64)):
        g = obs.create_group(name)
        _link_step_time(g, position)
        g.create_dataset("value", data=np.asarray(frames[key], dtype=dtype))
    obs["frame_phase/value"].attrs["unit"] = "1"
    for name, (step, time, value, unit) in observables.items():
        g = obs.create_group(name)
        _step_time(g, np.asarray(step, dtype=np.int64), np.asarray(time, dtype=np.float64))
        g.create_dataset("value", data=np.asarray(value)).attrs["unit"] = unit
    params = f.create_group("parameters")
    params.attrs["config_yaml"] = config_yaml
    f.create_dataset("xdmf/connectivity", data=np.arange(n, dtype=np.int32).reshape(n, 1))


def _step_time(group, steps, times):
    group.create_dataset("step", data=steps)
    group.create_dataset("time", data=times).attrs["unit"] = "s"


def _link_step_time(group, source):
    """H5MD: elements sampled together share step and time (hard links)."""
    group["step"] = source["step"]
    group["time"] = source["time"]


def atomic_write_text(path: Path, text: str):
    """Write ``text`` to ``path`` through a temporary file and a rename (never a half-written file)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


# ---------------------------------------------------------------- reading
def trajectory_path(source) -> Path:
    """The trajectory file of a run folder (``trajectory.h5md``, else a layout-1 ``trajectory.h5``) or a file."""
    p = Path(source)
    if p.is_dir():
        for name in (TRAJECTORY_NAME, LEGACY_TRAJECTORY_NAME):
            if (p / name).is_file():
                return p / name
        raise TrajectoryError(f"{p} holds no {TRAJECTORY_NAME}: not a run folder, or the run wrote no checkpoint yet")
    if not p.is_file():
        raise TrajectoryError(f"trajectory not found: {p}")
    return p


def si_factor(unit) -> float:
    """Factor from an H5MD unit string that warpdem writes to SI (``"nm"`` -> 1e-9)."""
    if isinstance(unit, bytes):
        unit = unit.decode()
    try:
        return _SI[unit or ""]
    except KeyError:
        raise TrajectoryError(f"unknown unit {unit!r} in a trajectory") from None


def missing_sources(path, datasets) -> list[str]:
    """Source files of virtual ``datasets`` (in the file ``path``) that are not on disk."""
    folder = Path(path).resolve().parent
    missing = set()
    for ds in datasets:
        if ds.is_virtual:
            for m in ds.virtual_sources():
                if m.file_name != "." and not (folder / m.file_name).is_file():
                    missing.add(m.file_name)
    return sorted(missing)


class _Frames:
    """``traj.positions[k]``: frame k of one field as float64 SI; ``len()`` is the frame count."""

    def __init__(self, traj, field):
        self._traj, self._field = traj, field

    def __len__(self):
        return self._traj.n_frames

    def __getitem__(self, k):
        return self._traj.frame(k, self._field)


class Trajectory:
    """Read a run's trajectory, layout 2 (``trajectory.h5md``) or 1 (``trajectory.h5``), in SI units.

    ``Trajectory(run_dir_or_file)``; attributes ``step``, ``time`` [s], ``kind`` (0 phase, 1 landing),
    ``phase`` (T,), ``diameter`` [m], ``species`` (N,), ``edges`` [m] (3,), ``periodic`` (3 bools),
    ``config_yaml``, ``fields``; ``frame(k, field)`` / ``positions[k]``: (N, 3) float64 [m, m s-1,
    rad s-1]; ``observable(name)`` -> (step, time, value, unit). Raises :class:`TrajectoryError`
    with one line when the file is missing or its frame segments are not beside it.
    """

    def __init__(self, source):
        self.path = trajectory_path(source)
        try:
            self.file = h5py.File(self.path, "r")
        except OSError as exc:
            raise TrajectoryError(f"cannot read {self.path}: {exc}") from None
        try:
            self._load()
        except BaseException:
            self.file.close()
            raise

    def _load(self):
        f = self.file
        self.layout = int(f.attrs.get("warpdem_layout", 1))
        try:
            g = f["particles/all"]
            self.fields = [name for name in FRAME_FIELDS if name in g]
            values = [g[f"{name}/value"] for name in self.fields]
        except KeyError as exc:
            raise TrajectoryError(f"{self.path} is not a warpdem trajectory: {exc}") from None
        missing = missing_sources(self.path, values)
        if missing:
            shown = ", ".join(missing[:3]) + (f" and {len(missing) - 3} more" if len(missing) > 3 else "")
            raise TrajectoryError(
                f"{self.path} is incomplete: its frames are in {len(missing)} missing segment file(s) ({shown}); "
                f"copy the frames/ folder beside it, or make a self-contained copy with 'warpdem export RUN_DIR'")
        self._values = dict(zip(self.fields, values))
        self._scale = {name: si_factor(ds.attrs.get("unit", "")) for name, ds in self._values.items()}
        pos = g["position"]
        self.step, self.time = pos["step"][()], pos["time"][()]
        per_frame = f["observables"] if self.layout >= 2 else g
        self.kind = per_frame["frame_kind/value"][()]
        self.phase = per_frame["frame_phase/value"][()]
        d = g["diameter"]
        self.diameter = d[()] * si_factor(d.attrs.get("unit", "m"))
        self.species = g["species"][()]
        edges = g["box/edges"]
        if isinstance(edges, h5py.Group):  # layout 2: time series
            value = edges["value"]
            self.edges = (value[0] if len(value) else np.full(3, np.nan)) * si_factor(value.attrs.get("unit", ""))
        else:
            self.edges = edges[()] * si_factor(edges.attrs.get("unit", "m"))
        self.periodic = tuple(b in (b"periodic", "periodic") for b in g["box"].attrs["boundary"])
        self.config_yaml = f["parameters"].attrs["config_yaml"]
        self.positions = _Frames(self, "position")

    @property
    def n_frames(self) -> int:
        return len(self.step)

    @property
    def n_particles(self) -> int:
        return len(self.diameter)

    def frame(self, k, field="position") -> np.ndarray:
        """Frame ``k`` of ``field`` as (N, 3) float64 in SI units."""
        return self._values[field][k].astype(np.float64) * self._scale[field]

    def observable_names(self) -> list[str]:
        names = []
        self.file["observables"].visititems(lambda name, obj: names.append(name[:-6])
                                            if name.endswith("/value") else None)
        return [name for name in names if name not in PER_FRAME_OBSERVABLES]

    def observable(self, name):
        """(step, time [s], value, unit) of ``/observables/<name>``."""
        g = self.file["observables"][name]
        value = g["value"]
        unit = value.attrs.get("unit", "")
        return g["step"][()], g["time"][()], value[()], unit.decode() if isinstance(unit, bytes) else unit

    def close(self):
        self.file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_trajectory(source) -> Trajectory:
    """:class:`Trajectory` of a run folder or trajectory file."""
    return Trajectory(source)
