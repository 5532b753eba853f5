"""The run folder as a resource: one writer at a time, a clean start, the config as it ran.

- :class:`FolderLock` holds an exclusive OS lock on ``RUN_DIR/.lock`` (``fcntl.flock`` on POSIX,
  ``msvcrt.locking`` on Windows) for the whole run; a second ``warpdem run`` into the same folder
  is refused at once. The OS releases the lock when the process dies, even by SIGKILL, so a
  killed run never leaves a stale lock behind.
- :func:`clear_unfinished` removes what a run killed before its first checkpoint left (it
  cannot be resumed), so that the same ``warpdem run`` command simply starts again; a folder
  whose files no warpdem run wrote is refused, never cleared.
- :func:`config_text` is ``config.yaml``: the resolved config that is running, headed by the
  history of the run (started, each resume with its ``--set`` overrides) as YAML comments.
"""

from __future__ import annotations

import os
import shutil
from datetime import datetime, timezone
from pathlib import Path

import yaml

from .errors import WarpdemError


class RunFolderBusyError(WarpdemError):
    """Another process is writing into this run folder, or it holds files that no warpdem run wrote."""


class FolderLock:
    """Exclusive lock on ``folder/.lock``; ``release()`` (or process exit) frees it."""

    def __init__(self, folder):
        self.path = Path(folder) / ".lock"
        self.created = not self.path.exists()  # release(discard=True) then removes the file again
        self._fh = open(self.path, "a+")
        try:
            try_lock(self._fh)
        except OSError:
            self._fh.close()
            self._fh = None
            raise RunFolderBusyError(
                f"{folder} is in use by another warpdem run (it holds {self.path.name}); wait for it to "
                f"finish or choose another --out") from None
        self._fh.seek(0)
        self._fh.truncate()
        self._fh.write(f"pid {os.getpid()}\n")
        self._fh.flush()

    def release(self, discard: bool = False):
        """Free the lock; ``discard``: also remove the lock file if this lock created it."""
        if self._fh is not None:
            if discard and self.created:
                self.path.unlink(missing_ok=True)
            unlock(self._fh)
            self._fh.close()
            self._fh = None

    @property
    def held(self) -> bool:
        return self._fh is not None


try:
    import fcntl

    def try_lock(fh):
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)

    def unlock(fh):
        fcntl.flock(fh.fileno(), fcntl.LOCK_UN)

except ImportError:  # pragma: no cover - Windows
    import msvcrt

    def try_lock(fh):
        fh.seek(0)
        msvcrt.locking(fh.fileno(), msvcrt.LK_NBLCK, 1)

    def unlock(fh):
        fh.seek(0)
        msvcrt.locking(fh.fileno(), msvcrt.LK_UNLCK, 1)


#: What a run writes into its folder (besides the lock); a fresh start removes leftovers of these.
RUN_OUTPUTS = ("config.yaml", "log.txt", "trajectory.h5", "trajectory.h5md", "trajectory.xdmf",
               "checkpoint.npz.tmp", "frames")


def is_warpdem_run(folder) -> bool:
    """Whether ``folder`` holds a warpdem run (its config.yaml carries warpdem's header)."""
    config = Path(folder) / "config.yaml"
    try:
        with open(config, "rb") as fh:
            return fh.read(len(CONFIG_HEADER.encode())).decode("utf-8", "replace") == CONFIG_HEADER
    except OSError:
        return False


def clear_unfinished(folder) -> list[str]:
    """Remove the outputs of a warpdem run that never reached a checkpoint; returns the names removed.

    Only a folder that holds a warpdem run (:func:`is_warpdem_run`) is cleared; a folder with other
    files of those names (a user's own config.yaml, log.txt, frames/) is refused, never cleared.
    """
    folder = Path(folder)
    present = [name for name in RUN_OUTPUTS if (folder / name).exists()]
    if not present:
        return []
    if not is_warpdem_run(folder):
        raise RunFolderBusyError(
            f"{folder} holds {', '.join(present)} that no warpdem run wrote; choose an empty or new --out "
            f"(warpdem does not overwrite other files)")
    for name in present:
        path = folder / name
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()
    return present


HISTORY_PREFIX = "# history: "


def history_of(text: str) -> list[str]:
    """The history lines of a config.yaml written by :func:`config_text`."""
    return [line[len(HISTORY_PREFIX):] for line in text.splitlines() if line.startswith(HISTORY_PREFIX)]


def history_entry(what: str, step: int, overrides=(), device: str | None = None) -> str:
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    sets = "".join(f" --set {o}" for o in overrides)
    on = f" on {device}" if device else ""
    return f"{stamp} {what} at step {step}{on}{sets}"


CONFIG_HEADER = "# warpdem run configuration: the resolved config that is running now\n"


def config_text(mapping: dict, history: list[str]) -> str:
    """config.yaml: the resolved config (loadable as it is) headed by the run's history."""
    head = CONFIG_HEADER
    head += "".join(f"{HISTORY_PREFIX}{line}\n" for line in history)
    return head + yaml.safe_dump(mapping, sort_keys=False)
