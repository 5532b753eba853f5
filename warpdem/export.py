"""``warpdem export RUN_DIR``: a self-contained copy of a run's trajectory.

``trajectory.h5md`` in a run folder is a set of virtual datasets over ``frames/segment_*.h5``;
copied alone it has no frames. The export writes ``RUN_DIR/export/trajectory.h5md`` (or
``--out DIR``) holding every frame itself (``/frames/<field>/<frame:06d>``, the H5MD datasets
being virtual datasets into the same file) in layout 2, plus its ``trajectory.xdmf``: the two files
can be copied anywhere. Layout-1 run folders (``trajectory.h5``) are converted.
"""

from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np

from .h5md import (
    _TO_FILE,
    FRAME_FIELDS,
    TRAJECTORY_NAME,
    XDMF_NAME,
    Trajectory,
    write_master,
)
from .xdmf import write_xdmf


def export_run(run_dir, out=None, *, compression="gzip") -> Path:
    """Write the self-contained trajectory of ``run_dir`` into ``out`` (default RUN_DIR/export); returns its path."""
    run_dir = Path(run_dir)
    out = Path(out) if out is not None else run_dir / "export"
    path = out / TRAJECTORY_NAME
    tmp = path.with_name(path.name + ".tmp")
    src = Trajectory(run_dir)  # raises for a broken copy before anything is created
    out.mkdir(parents=True, exist_ok=True)
    with src, h5py.File(tmp, "w") as dst:
        sources = {}
        for field in src.fields:
            group = dst.create_group(f"frames/{field}")
            group.attrs["unit"] = FRAME_FIELDS[field]
            refs = []
            for k in range(src.n_frames):  # a frame without this field (see h5md.publish) is exported as NaN
                name = f"frames/{field}/{k:06d}"
                data = src.frame(k, field) * _TO_FILE.get(field, 1.0)
                dst.create_dataset(name, data=data.astype(np.float32), compression=compression)
                refs.append((".", name))
            sources[field] = refs
        observables = {name: src.observable(name) for name in src.observable_names()}
        frames = {"step": src.step, "time": src.time, "kind": src.kind, "phase": src.phase}
        write_master(dst, n=src.n_particles, diameter=src.diameter, species=src.species, box_edges=src.edges,
                     periodic=src.periodic, config_yaml=src.config_yaml, frames=frames, sources=sources,
                     observables=observables)
        times = src.time
        n = src.n_particles
    os.replace(tmp, path)
    write_xdmf(out / XDMF_NAME, n=n, times=times, sources=sources, master=path.name)
    return path
