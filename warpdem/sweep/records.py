"""What a sweep point leaves in its folder, and its lock: names and readers shared by the sweep modules."""

from __future__ import annotations

import json
from pathlib import Path

from .. import jsonio
from ..h5md import atomic_write_text
from ..rundir import try_lock, unlock

RECORD = "point.json"
FINAL_STATE = "final_state.npz"
INITIAL_STATE = "initial_state.npz"
LOCK = "point.lock"


def read_record(folder) -> dict | None:
    """The point.json of a point folder, or None (missing or unreadable)."""
    try:
        return json.loads((Path(folder) / RECORD).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def write_record(folder, record: dict):
    """Write point.json atomically (temporary file, then rename)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder / RECORD, jsonio.dumps(record, indent=2))


class PointLock:
    """Exclusive OS lock on ``folder/point.lock`` (flock: the OS frees it when the process dies)."""

    def __init__(self, folder):
        self._fh = open(Path(folder) / LOCK, "a+")
        try:
            try_lock(self._fh)
        except OSError:
            self._fh.close()
            self._fh = None
            raise BlockingIOError(f"{folder} is being run by another process") from None

    def release(self):
        if self._fh is not None:
            unlock(self._fh)
            self._fh.close()
            self._fh = None
