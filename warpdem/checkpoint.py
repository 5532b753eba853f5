"""Checkpoints: the complete device state of a Simulation in one .npz file, written atomically.

Contents: particle state and the forces of the current step (velocity Verlet needs them), in
device order with the order itself (``particle_ids``: the user's index at each device index),
the pair contact table (partners, F_n, S, F_t, sliding) with the neighbour list's reference
positions and rebuild bookkeeping, the wall contact table, the device clock, statistics
accumulators, plus metadata: step, time, dt, config physics hash, the storage precision of the
contact history (``history_precision``), warpdem and warp versions. Every array is saved in the
dtype it has on the device (the history in float32 or float64), so on CPU a resumed run is
bitwise identical to an uninterrupted one. The file is a compressed .npz, with the pair table's slots
beyond each row's count (never read) written as zeros: about 11 MB for a 60k-sphere layer in a
random packing (docs/output.md). A checkpoint resumes only into a simulation whose
history has the same storage precision: a different one is refused with a CheckpointError (the
precision is part of the physics hash; checkpoints without the key were written in float64),
unless the caller asks for ``convert_precision``, which casts the history on loading (logged at
INFO; e.g. to start float32 runs from one settled float64 state). The file is written to ``<path>.tmp`` and renamed over ``path``, so a
checkpoint on disk is always complete.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import zipfile
import zlib
from pathlib import Path

import numpy as np
import warp as wp

from ._version import __version__
from .config import PrecisionConfig, physics_hash
from .contacts import LAYOUT as CONTACT_LAYOUT
from .contacts import convert_layout, listed_mask, slot_index
from .errors import WarpdemError
from .kernels.ids import WALL_NAMES
from .stats import INTERVAL_FIELDS


#: Version of the checkpoint layout. 1: before versions were recorded (same arrays, loads);
#: 2: "format" in the metadata; 3: contact tables slot-major ("contact_layout"), older ones are
#: reordered on loading; 4: arrays in the device order of spatial reordering, with ``particle_ids``
#: (older ones are in the user's order); 5: pair rows owned by index parity after a reordering
#: (``nl_balanced``): a warpdem that reads at most format 4 would own them by the lower index and
#: lose the history of the others at its next rebuild, so it must refuse these; 6: the wall table
#: holds only the walls the box has (``walls``: their names, the table's columns), older ones hold all
#: six and their absent walls' columns (never in contact) are dropped on loading; the pair table has
#: a spill pool for its long rows (``pair_spill``: its slots, after the rows' ``pair_capacity`` each).
CHECKPOINT_FORMAT = 6


#: Arrays newer than some checkpoints: absent ones start at zero (a statistics accumulator; the
#: neighbour list's rehome flag, off in every run before spatial reordering; its balanced flag,
#: off in every checkpoint before format 5, whose writers owned every pair by the lower index).
ADDED_LATER = ("stats_work_slide", "nl_rehome", "nl_balanced")


log = logging.getLogger(__name__)


class CheckpointError(WarpdemError):
    """A checkpoint is missing, unreadable or does not match the run it should resume."""


def _arrays(sim):
    """Every device array a checkpoint holds: the union of the parts' own (the model follows from
    the config and the particles, so it is not saved)."""
    out = {**sim.state_arrays(), **sim.neighbors.arrays(), **sim.contacts.arrays()}
    if sim.statistics is not None:
        s = sim.statistics.record
        for field in INTERVAL_FIELDS:
            out[f"stats_{field}"] = getattr(s, field)
    return out


def save_checkpoint(sim, path, *, extra: dict | None = None) -> Path:
    """Write the simulation's complete state to ``path`` (.npz) atomically; returns the path."""
    path = Path(path)
    wp.synchronize_device(sim.device)
    data = {name: arr.numpy() for name, arr in _arrays(sim).items()}
    _clear_unused_slots(data, sim.contacts.pairs)
    meta = {
        "format": CHECKPOINT_FORMAT, "contact_layout": CONTACT_LAYOUT, "pair_capacity": sim.contacts.capacity,
        "pair_spill": sim.contacts.spill,
        "step": sim.steps, "time": sim.time, "dt": sim.dt, "n": sim.n,
        "physics_hash": physics_hash(sim.config), "history_precision": sim.contacts.precision,
        "walls": [WALL_NAMES[w] for w in sim.contacts.wall_ids],
        "warpdem": __version__, "warp": wp.__version__,
        "statistics": None if sim.statistics is None else sim.statistics.state_dict(),
        "extra": extra or {},
    }
    data["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, **data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def _clear_unused_slots(data: dict, table):
    """Zero, in the host copies ``data``, the slots of the pair table beyond each row's count: no kernel
    reads them (every loop runs to the count), and zeros compress to almost nothing."""
    count = data["pair_count"]
    slots = table.rows * table.capacity + table.spill_capacity
    spill = data.get("pair_spill_start")
    index = slot_index(table.rows, table.capacity, count=count if spill is not None else None, spill_start=spill)
    used = np.zeros(slots, dtype=bool)
    used[index[listed_mask({"partner": index, "count": count})]] = True  # index has a host view's shape
    for name, values in data.items():
        if name.startswith("pair_") and name not in ("pair_count", "pair_spill_start") and len(values) == slots:
            data[name] = values = values.copy()  # on the CPU .numpy() is the device memory itself
            values[~used] = 0


#: What a damaged .npz raises while it is read (truncated, overwritten, not a zip at all).
_DAMAGED = (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile, zlib.error)


def read_meta(path) -> dict:
    try:
        with np.load(path) as data:
            meta = json.loads(bytes(data["meta"]).decode())
    except _DAMAGED as exc:
        raise CheckpointError(f"cannot read checkpoint {path} (damaged or truncated: {type(exc).__name__}: "
                              f"{exc}); it cannot be resumed, start the run again") from None
    if not isinstance(meta, dict) or not {"step", "n", "physics_hash"} <= set(meta):
        raise CheckpointError(f"{path} is not a warpdem checkpoint (its metadata lacks step, n, physics_hash)")
    version = meta.get("format", 1)
    if version > CHECKPOINT_FORMAT:
        raise CheckpointError(f"checkpoint {path} has format {version}, written by warpdem {meta.get('warpdem')}; "
                              f"this warpdem ({__version__}) reads formats 1 to {CHECKPOINT_FORMAT}")
    return meta


def _wall_columns(values: np.ndarray, n: int, stored: int, columns: list[int], layout: str) -> np.ndarray:
    """The ``columns`` of a flat wall-table array of ``stored`` columns, as a slot-major array of len(columns)."""
    values = convert_layout(values, n, stored, layout)  # slot-major: column k is values[k n:(k + 1) n]
    return values.reshape(stored, n, *values.shape[1:])[columns].reshape(len(columns) * n, *values.shape[1:])


def history_precision(meta: dict) -> str:
    """The storage precision of a checkpoint's contact history (float64 before it was recorded)."""
    return meta.get("history_precision", "float64")


def load_checkpoint(sim, path, *, convert_precision: bool = False) -> dict:
    """Restore a checkpoint into a Simulation built from the same physics config; returns its metadata.

    ``convert_precision``: a checkpoint whose contact history has another storage precision than
    the simulation's is cast to it (float64 to float32 rounds once) instead of refused; the rest of
    the physics config must still match.
    """
    meta = read_meta(path)
    stored, wanted = history_precision(meta), sim.contacts.precision
    config = sim.config
    if stored != wanted:
        if not convert_precision:
            raise CheckpointError(
                f"checkpoint {path} stores the contact history in {stored}, this simulation in {wanted} "
                f"(precision.history); resume it with precision.history: {stored} (--set precision.history={stored})"
            )
        config = dataclasses.replace(config, precision=PrecisionConfig(history=stored))
        log.info("checkpoint %s: contact history converted from %s to %s storage", path, stored, wanted)
    if meta["physics_hash"] != physics_hash(config):
        raise CheckpointError(
            f"checkpoint {path} was written with a different physics config (hash {meta['physics_hash'][:12]}, "
            f"this config {physics_hash(config)[:12]}); resuming would mix two models. Change only output, "
            f"device, name, statistics or the run length when resuming"
        )
    if meta["n"] != sim.n:
        raise CheckpointError(f"checkpoint {path} holds {meta['n']} particles, the simulation {sim.n}")
    layout = meta.get("contact_layout", "row-major")  # formats 1 and 2 were row-major
    walls = [WALL_NAMES[w] for w in sim.contacts.wall_ids]
    stored_walls = meta.get("walls", list(WALL_NAMES))  # before format 6: all six columns
    if not set(walls) <= set(stored_walls):
        raise CheckpointError(f"checkpoint {path} has the walls {stored_walls}, this simulation {walls}")
    columns = [stored_walls.index(w) for w in walls]
    try:
        with np.load(path) as data:
            if "pair_partner" in data and sim.n:
                # the checkpoint's sizes (before format 6 no spill pool: every slot is in the rows, which could
                # grow); resized when either differs, even if the totals agree
                spill = int(meta.get("pair_spill", 0))
                capacity = (data["pair_partner"].shape[0] - spill) // sim.n
                if (capacity, spill) != (sim.contacts.capacity, sim.contacts.spill):
                    sim.set_contact_capacity(capacity, spill)
            # the device order the arrays were saved in (before spatial reordering: the user's order);
            # the model is rebuilt in the user's order, so it is brought into that order first
            ids = data["particle_ids"] if "particle_ids" in data else np.arange(sim.n)
            sim.adopt_order(ids)
            for name, arr in _arrays(sim).items():
                if name == "particle_ids":
                    continue
                if name not in data:
                    if name in ADDED_LATER and (name != "stats_work_slide" or "stats_work_diss" in data):
                        arr.zero_()  # newer than the checkpoint: starts from zero
                        continue
                    raise CheckpointError(f"checkpoint {path} lacks '{name}' (statistics on now but off then?)")
                values, source = data[name], layout
                if (name.startswith("wall_") and columns != list(range(len(stored_walls)))
                        and name != "wall_count" and values.shape[0] == sim.n * len(stored_walls)):
                    values, source = _wall_columns(values, sim.n, len(stored_walls), columns, layout), CONTACT_LAYOUT
                if values.shape != tuple(arr.shape) + tuple(getattr(arr.dtype, "_shape_", ())):
                    raise CheckpointError(f"checkpoint {path}: '{name}' has shape {values.shape}, "
                                          f"the simulation's is {arr.shape}")
                if name.startswith(("pair_", "wall_")) and name not in ("pair_count", "wall_count"):
                    table = sim.contacts.pairs if name.startswith("pair_") else sim.contacts.walls
                    values = convert_layout(values, table.rows, table.capacity, source)
                # (a converted history is cast here: float64 to float32 rounds to nearest, the reverse is exact)
                arr.assign(wp.array(values, dtype=arr.dtype, device=sim.device))
    except _DAMAGED as exc:
        raise CheckpointError(f"cannot read checkpoint {path} (damaged or truncated: {type(exc).__name__}); "
                              f"it cannot be resumed, start the run again") from None
    sim.resume_at(meta["step"])
    if sim.statistics is not None and meta.get("statistics"):
        sim.statistics.load_state_dict(meta["statistics"])
    return meta
