"""Contacts: the pair and wall history tables of a simulation, in one place.

The neighbour list only indexes the pair table (which partners a row lists); the history itself
(F_n, S, F_t, sliding flag, rolling moment) lives here, with the wall table beside it. One field
descriptor, :data:`CONTACT_FIELDS`, drives allocation, byte counts, checkpoint arrays and host
views; the device-side layout (the slot address) is ``warpdem.kernels.contacts.contact_slot``.
Changing the layout or the precision of the history touches these two files only.

The storage precision of the history fields (F_n, S, F_t, M_r) is a property of each table:
"float64" or "float32" (config ``precision.history``; the kernels compute in float64 either way,
``warpdem.kernels.contacts``). Partners, counts and sliding flags are int32 in both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from .kernels.contacts import STORAGE, TABLE_STRUCTS, copy_rows_resized, for_table, gather_rows
from .kernels.ids import WALL_NAMES, Wall


#: Storage precisions of the history (config ``precision.history``).
PRECISIONS = tuple(TABLE_STRUCTS)


@dataclass(frozen=True)
class ContactField:
    """One per-slot array of a contact table: name, kind, rolling-only.

    ``kind``: "index" (int32 in every table), or "scalar" / "vector": history, stored in the
    table's precision (``STORAGE``: float64 / vec3d or float32 / vec3f).
    """

    name: str
    kind: str
    rolling_only: bool = False

    @property
    def history(self) -> bool:
        return self.kind != "index"

    def dtype(self, precision: str):
        """The Warp dtype of this field in a table of ``precision``."""
        if not self.history:
            return wp.int32
        scalar, vector = STORAGE[_checked(precision)]
        return scalar if self.kind == "scalar" else vector

    def nbytes(self, precision: str) -> int:
        """Bytes per slot in a table of ``precision``."""
        return wp.types.type_size_in_bytes(self.dtype(precision))


CONTACT_FIELDS = (
    ContactField("partner", "index"),
    ContactField("normal_force", "scalar"),
    ContactField("overlap", "scalar"),
    ContactField("tangential_force", "vector"),
    ContactField("sliding", "index"),
    ContactField("rolling_torque", "vector", rolling_only=True),
)


def _checked(precision: str) -> str:
    if precision not in STORAGE:
        raise ValueError(f"history precision {precision!r}: one of {', '.join(PRECISIONS)}")
    return precision


def allocate_table(rows: int, capacity: int, device, rolling: bool = False, precision: str = "float64",
                   spill: int = 0):
    """A zeroed table of ``capacity`` slots for each of ``rows`` rows and a spill pool of ``spill`` slots
    for longer rows (``rolling``: moment history too), its history stored in ``precision``
    ("float64" or "float32")."""
    table = TABLE_STRUCTS[_checked(precision)]()
    table.capacity = int(capacity)
    table.rows = int(rows)
    table.spill_capacity = int(spill)
    table.rolling = 1 if rolling else 0
    table.count = wp.zeros(rows, dtype=wp.int32, device=device)
    table.spill_start = wp.zeros(rows if spill else 1, dtype=wp.int32, device=device)
    slots = max(rows * capacity + spill, 1)
    for f in CONTACT_FIELDS:
        size = slots if (rolling or not f.rolling_only) else 1
        setattr(table, f.name, wp.zeros(size, dtype=f.dtype(precision), device=device))
    return table


def table_precision(table) -> str:
    """The storage precision of a table's history: "float64" or "float32"."""
    return "float32" if table.normal_force.dtype == wp.float32 else "float64"


def slot_bytes(rolling: bool = False, precision: str = "float64") -> int:
    """Device bytes of one slot (every per-slot field) with its history in ``precision``."""
    return sum(f.nbytes(precision) for f in CONTACT_FIELDS if rolling or not f.rolling_only)


def table_bytes(rows: int, capacity: int, rolling: bool = False, precision: str = "float64", spill: int = 0) -> int:
    """Device bytes of one table (row counts, spill starts if it has a pool, every per-slot field of the
    main block and the pool) with its history in ``precision``."""
    return rows * 4 + (rows * 4 if spill else 0) + (rows * capacity + spill) * slot_bytes(rolling, precision)


def held_fields(table) -> list[str]:
    """Names of the arrays the table holds: ``count``, ``spill_start`` if it has a spill pool, and every
    per-slot field it allocates."""
    return ["count", *(["spill_start"] if table.spill_capacity else []),
            *(f.name for f in CONTACT_FIELDS if table.rolling or not f.rolling_only)]


def table_arrays(table, prefix: str) -> dict:
    """name -> device array of every array the table holds (checkpoint names ``<prefix>_<field>``)."""
    return {f"{prefix}_{name}": getattr(table, name) for name in held_fields(table)}


#: Layout of the flat per-slot arrays, recorded in checkpoints: "slot-major" (k * rows + row).
LAYOUT = "slot-major"


def slot_index(rows: int, capacity: int, layout: str = LAYOUT, *, count=None, spill_start=None) -> np.ndarray:
    """Host twin of ``kernels.contacts.contact_slot``: flat slot of (row, k), shape (rows, capacity).

    ``layout``: "slot-major" (this version) or "row-major" (checkpoints of format <= 2). With the
    rows' ``count`` and ``spill_start`` (a table with a spill pool), shape (rows, max(capacity, longest
    row)): slots k >= capacity of a row are its run in the pool where k < count, else -1.
    """
    if layout == "row-major":
        return np.arange(rows)[:, None] * capacity + np.arange(capacity)[None, :]
    main = np.arange(capacity)[None, :] * rows + np.arange(rows)[:, None]
    width = max(capacity, int(np.max(count, initial=0))) if count is not None else capacity
    if width == capacity:
        return main
    k = np.arange(capacity, width)[None, :]
    spilled = rows * capacity + np.asarray(spill_start)[:, None] + (k - capacity)
    return np.concatenate([main, np.where(k < np.asarray(count)[:, None], spilled, -1)], axis=1)


def convert_layout(values: np.ndarray, rows: int, capacity: int, source: str, target: str = LAYOUT) -> np.ndarray:
    """Reorder a flat per-slot array from the ``source`` layout to ``target`` (checkpoint loading)."""
    if source == target or values.shape[0] != rows * capacity:
        return values
    out = np.empty_like(values)
    out[slot_index(rows, capacity, target).ravel()] = values[slot_index(rows, capacity, source).ravel()]
    return out


def host_view(table) -> dict[str, np.ndarray]:
    """Numpy copies of a table, per row and slot: ``count`` (N,), every field (N, W[, 3]) with W the
    capacity or the longest row if longer (its spilled slots in order; zero beyond a row's count);
    the history as float64 whatever its storage precision (a float32 value converts exactly)."""
    count = table.count.numpy().copy()
    spill = table.spill_start.numpy() if table.spill_capacity else None
    index = slot_index(table.rows, table.capacity, count=count if table.spill_capacity else None, spill_start=spill)
    unused = index < 0
    view = {"count": count}
    for f in CONTACT_FIELDS:
        if table.rolling or not f.rolling_only:
            values = getattr(table, f.name).numpy()[np.where(unused, 0, index)]
            values[unused] = 0
            view[f.name] = values.astype(np.float64) if f.history else values
    return view


def expand_wall_view(view: dict[str, np.ndarray], wall_ids) -> dict[str, np.ndarray]:
    """A wall table's host view (columns = ``wall_ids``) spread over all six walls in WALL_NAMES order:
    the columns of absent walls are zero (never in contact)."""
    out = {"count": view["count"]}
    columns = list(wall_ids)
    for name, values in view.items():
        if name != "count":
            full = np.zeros((values.shape[0], len(WALL_NAMES), *values.shape[2:]), dtype=values.dtype)
            full[:, columns] = values
            out[name] = full
    return out


def listed_mask(view: dict[str, np.ndarray]) -> np.ndarray:
    """(N, W) bool of a host view (:func:`host_view`): the slots its rows use (k < count)."""
    return np.arange(view["partner"].shape[1])[None, :] < view["count"][:, None]


class Contacts:
    """The pair table (with a scratch twin for rebuilds) and the wall table of N particles.

    Args:
        n: particles; capacity: pair slots per row in the main block (the partners a row owns; longer
            rows continue in the spill pool); spill: slots of the pair tables' spill pool;
        walls: the walls the box has (``Box.present_walls``), one wall-table column each, in this
            order (default: all six); absent walls take no memory;
        pair_rolling / wall_rolling: hold rolling-moment history (rolling resistance on);
        precision: storage of the history in all three tables, "float64" or "float32".
    """

    def __init__(self, n: int, capacity: int, device, *, spill: int = 0, walls=tuple(Wall), pair_rolling: bool = False,
                 wall_rolling: bool = False, precision: str = "float64"):
        self.n, self.capacity, self.spill, self.device = int(n), int(capacity), int(spill), device
        self.precision = _checked(precision)
        self.wall_ids = tuple(Wall(w) for w in walls)
        if not self.wall_ids or list(self.wall_ids) != sorted(set(self.wall_ids)):
            raise ValueError(f"walls {self.wall_ids}: one or more distinct walls in Wall order")
        self.pairs = self._table(capacity, pair_rolling)
        self.scratch = self._table(capacity, pair_rolling)  # the rebuild writes here first
        self.walls = self._table(len(self.wall_ids), wall_rolling)

    def wall_column(self, wall: Wall) -> int:
        """The wall table's column of ``wall`` (ValueError if the box has no such wall)."""
        if wall not in self.wall_ids:
            raise ValueError(f"the box has no {Wall(wall).name.lower()} wall (walls: "
                             f"{', '.join(w.name.lower() for w in self.wall_ids)})")
        return self.wall_ids.index(wall)

    def _table(self, capacity: int, rolling: bool, spill: int = 0):
        return allocate_table(self.n, capacity, self.device, rolling, self.precision, spill)

    def resize(self, capacity: int | None = None, *, spill: int | None = None, keep: bool = True):
        """Give the pair tables ``capacity`` slots per row and a pool of ``spill`` slots (None: as now),
        keeping every listed pair and its history in its row and slot order (``keep``; each spilled run
        is placed anew in the pool, ``kernels.contacts.copy_rows_resized``).

        ``keep=False``: empty tables (their contents are about to be overwritten, e.g. by a
        checkpoint). Device kernels captured with the old tables (CUDA graphs) must be captured again.
        """
        capacity = self.capacity if capacity is None else int(capacity)
        spill = self.spill if spill is None else int(spill)
        count = self.pairs.count.numpy() if self.n and keep else np.zeros(0, dtype=np.int64)
        needed = int(np.maximum(count.astype(np.int64) - capacity, 0).sum())
        if needed > spill:
            raise ValueError(f"the contact rows need {needed} spill slots beyond {capacity} a row, more than the "
                             f"{spill} asked for")
        rolling = bool(self.pairs.rolling)
        old, fresh = self.pairs, self._table(capacity, rolling, spill)
        if keep and self.n:
            wp.launch(for_table(copy_rows_resized, old), self.n, device=self.device,
                      inputs=[old, fresh, wp.zeros(1, dtype=wp.int32, device=self.device)])
        self.pairs = fresh
        self.scratch = self._table(capacity, rolling, spill)
        self.capacity, self.spill = capacity, spill

    def permute(self, perm: wp.array, inverse: wp.array):
        """The particles moved from device index perm[s] to s (``inverse``: the new index of each old
        one): rows move with their particle, partners are renumbered, every buffer is kept (captured
        graphs stay valid). A pair may then sit in the row that does not own it (kernels.neighbors.owns_pair) until the
        next rebuild."""
        for table, scratch, pair_rows in ((self.pairs, self.scratch, 1),
                                          (self.walls, self._table(len(self.wall_ids), bool(self.walls.rolling)), 0)):
            for name in held_fields(scratch):  # unused slots come out zero: the device state stays reproducible
                getattr(scratch, name).zero_()
            wp.launch(for_table(gather_rows, table), self.n, inputs=[table, perm, inverse, pair_rows, scratch], device=self.device)
            for name in held_fields(table):
                wp.copy(getattr(table, name), getattr(scratch, name))

    def arrays(self) -> dict:
        """Every array a checkpoint must hold (names ``pair_*`` and ``wall_*``)."""
        return {**table_arrays(self.pairs, "pair"), **table_arrays(self.walls, "wall")}

    def nbytes(self) -> int:
        """Device bytes of the three tables."""
        return (2 * table_bytes(self.n, self.capacity, bool(self.pairs.rolling), self.precision, self.spill)
                + table_bytes(self.n, len(self.wall_ids), bool(self.walls.rolling), self.precision))

    def pair_view(self) -> dict[str, np.ndarray]:
        return host_view(self.pairs)

    def wall_view(self) -> dict[str, np.ndarray]:
        """Wall history per particle and wall, all six columns in WALL_NAMES order (absent walls: zero)."""
        return expand_wall_view(host_view(self.walls), self.wall_ids)
