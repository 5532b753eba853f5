"""Parameter sweeps (``warpdem sweep``): many runs of one base config, on Dask or in this process.

:func:`load_sweep` parses a sweep file (:mod:`warpdem.sweep.spec`), :func:`run_sweep` runs its
points (:mod:`warpdem.sweep.run`) through an executor (:mod:`warpdem.sweep.executors`), and
:mod:`warpdem.sweep.results` writes the tables and figures. Dask is imported lazily, only for
cluster executors (``pip install 'warpdem[sweep]'``). docs/sweeps.md describes it all.
"""

from .run import SweepResult, run_sweep
from .spec import Point, Sweep, expand, load_sweep

__all__ = ["Point", "Sweep", "SweepResult", "expand", "load_sweep", "run_sweep"]
