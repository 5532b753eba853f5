"""Crash-safe H5MD 1.1 trajectory output.

Frames are appended to segment files ``frames/segment_NNNN.h5``; a segment is closed at every
checkpoint, and only then does ``trajectory.h5`` (the H5MD file users open) get rewritten,
atomically (temporary file + rename), with HDF5 virtual datasets that stitch the closed
segments together. A run killed at any moment therefore leaves ``trajectory.h5`` complete (it
references closed segments only); the open segment holds frames newer than the last
checkpoint and is discarded on resume, so no frame appears twice.

Layout of ``trajectory.h5`` (all datasets carry a ``unit`` attribute where they have one)::

    /h5md                       version [1, 1]; creator (name, version); author
    /particles/all              attribute frame = "container"
        box                     dimension 3, boundary [x, y, z] ("periodic" / "none"); edges [m]
        position/{step,time,value (T, N, 3) [m]}
        velocity/..., angular_velocity/...   (if output.velocities) [m s-1], [rad s-1]
        frame_kind/{step,time,value (T,)}    0 = phase snapshot, 1 = landing snapshot
        frame_phase/{step,time,value (T,)}   drive phase / 2 pi in [0, 1)
        diameter (N,) [m], species (N,)
    /observables/<name>/{step,time,value}    time series (container displacement, energies, ...)
    /parameters                 attribute config_yaml: the fully resolved configuration

Frame arrays are float32 (positions resolve 2e-9 m at 2 cm); checkpoints keep float64.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from ._version import __version__

FRAME_FIELDS = {"position": "m", "velocity": "m s-1", "angular_velocity": "rad s-1"}
PHASE, LANDING = 0, 1


class TrajectoryWriter:
    """Writes frames into segments and publishes them in ``trajectory.h5`` at each :meth:`commit`.

    Args:
        run_dir: the run folder.
        diameter, species: per-particle arrays, shape (N,).
        box_edges: [m], shape (3,); periodic: (bool, bool, bool).
        config_yaml: resolved configuration as YAML text.
        compression: "gzip", "lzf" or "none"; velocities: also write velocity and spin.
    """

    def __init__(self, run_dir, *, diameter, species, box_edges, periodic, config_yaml, compression="gzip",
                 velocities=False):
        self.run_dir = Path(run_dir)
        self.frames_dir = self.run_dir / "frames"
        self.frames_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.run_dir / "trajectory.h5"
        self.index_path = self.frames_dir / "index.json"
        self.diameter = np.asarray(diameter, dtype=np.float64)
        self.species = np.asarray(species, dtype=np.int32)
        self.n = len(self.diameter)
        self.box_edges = np.asarray(box_edges, dtype=np.float64)
        self.periodic = tuple(bool(p) for p in periodic)
        self.config_yaml = config_yaml
        self.compression = None if compression == "none" else compression
        self.fields = list(FRAME_FIELDS) if velocities else ["position"]
        self.segments: list[dict] = []  # committed: {"file", "frames", "step", "time", "kind", "phase"}
        self._active = None
        self._active_meta = None
        if self.index_path.exists():
            self.segments = json.loads(self.index_path.read_text())["segments"]

    # ------------------------------------------------------------ frames
    def write_frame(self, *, step: int, time: float, kind: int, phase: float, **arrays):
        """Append one frame to the open segment; arrays of shape (N, 3) for the configured fields."""
        if self._active is None:
            self._open_segment()
        f, meta = self._active, self._active_meta
        k = len(meta["step"])
        for name in self.fields:
            ds = f[name]
            ds.resize(k + 1, axis=0)
            ds[k] = np.asarray(arrays[name], dtype=np.float32)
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
        for field in self.fields:
            f.create_dataset(field, shape=(0, self.n, 3), maxshape=(None, self.n, 3), dtype=np.float32,
                             chunks=(1, self.n, 3), compression=self.compression)
        self._active = f
        self._active_meta = {"file": name, "step": [], "time": [], "kind": [], "phase": []}

    # ------------------------------------------------------------ commit
    def commit(self, observables: dict | None = None):
        """Close the open segment and atomically rewrite trajectory.h5 and the segment index.

        ``observables``: name -> (step array, time array, value array, unit).
        """
        if self._active is not None:
            self._active.close()
            meta = self._active_meta
            meta["frames"] = len(meta["step"])
            if meta["frames"]:
                self.segments.append(meta)
            else:
                (self.frames_dir / meta["file"]).unlink()
            self._active = self._active_meta = None
        _atomic_write_text(self.index_path, json.dumps({"segments": self.segments}))
        tmp = self.path.with_name(self.path.name + ".tmp")
        with h5py.File(tmp, "w") as f:
            self._write_master(f, observables or {})
        os.replace(tmp, self.path)

    def _write_master(self, f, observables):
        h5md = f.create_group("h5md")
        h5md.attrs["version"] = np.array([1, 1], dtype=np.int32)
        creator = h5md.create_group("creator")
        creator.attrs["name"] = "warpdem"
        creator.attrs["version"] = __version__
        h5md.create_group("author").attrs["name"] = "warpdem user"
        group = f.create_group("particles/all")
        group.attrs["frame"] = "container"
        box = group.create_group("box")
        box.attrs["dimension"] = 3
        box.attrs["boundary"] = np.array(["periodic" if p else "none" for p in self.periodic], dtype="S8")
        box.create_dataset("edges", data=self.box_edges).attrs["unit"] = "m"
        group.create_dataset("diameter", data=self.diameter).attrs["unit"] = "m"
        group.create_dataset("species", data=self.species)
        steps = np.array([s for seg in self.segments for s in seg["step"]], dtype=np.int64)
        times = np.array([t for seg in self.segments for t in seg["time"]], dtype=np.float64)
        total = len(steps)
        for field in self.fields:
            layout = h5py.VirtualLayout(shape=(total, self.n, 3), dtype=np.float32)
            start = 0
            for seg in self.segments:
                src = h5py.VirtualSource(f"frames/{seg['file']}", field, shape=(seg["frames"], self.n, 3))
                layout[start:start + seg["frames"]] = src
                start += seg["frames"]
            g = group.create_group(field)
            _step_time(g, steps, times)
            g.create_virtual_dataset("value", layout, fillvalue=np.nan).attrs["unit"] = FRAME_FIELDS[field]
        for name, key, dtype in (("frame_kind", "kind", np.int8), ("frame_phase", "phase", np.float64)):
            g = group.create_group(name)
            _step_time(g, steps, times)
            g.create_dataset("value", data=np.array([v for seg in self.segments for v in seg[key]], dtype=dtype))
        obs = f.create_group("observables")
        for name, (step, time, value, unit) in observables.items():
            g = obs.create_group(name)
            _step_time(g, np.asarray(step, dtype=np.int64), np.asarray(time, dtype=np.float64))
            g.create_dataset("value", data=np.asarray(value)).attrs["unit"] = unit
        params = f.create_group("parameters")
        params.attrs["config_yaml"] = self.config_yaml

    # ------------------------------------------------------------ resume
    def discard_uncommitted(self, keep_segments: int):
        """Drop segments beyond the first ``keep_segments`` (frames newer than the checkpoint)."""
        for seg in self.segments[keep_segments:]:
            (self.frames_dir / seg["file"]).unlink(missing_ok=True)
        self.segments = self.segments[:keep_segments]
        for stray in self.frames_dir.glob("segment_*.h5"):
            if stray.name not in {seg["file"] for seg in self.segments}:
                stray.unlink()

    def close(self):
        if self._active is not None:
            self._active.close()
            self._active = None


def _step_time(group, steps, times):
    group.create_dataset("step", data=steps)
    group.create_dataset("time", data=times).attrs["unit"] = "s"


def _atomic_write_text(path: Path, text: str):
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
