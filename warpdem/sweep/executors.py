"""Where the points run: in this process, or on a Dask cluster (local CPU, local GPU, an address, SLURM).

Every executor calls the same :func:`warpdem.sweep.worker.run_point`, so results are identical
(bitwise on CPU). Dask is imported only here, and only when a cluster is asked for.

- in-process (``run_sweep(..., client=None)``): one point at a time, in this process, no Dask;
- :func:`local_cpu`: ``distributed.LocalCluster`` with N single-threaded worker processes;
- :func:`local_gpu`: one worker per GPU, each pinned to it: dask-cuda's ``LocalCUDACluster``
  when installed, else a ``distributed.SpecCluster`` of nannies with ``CUDA_VISIBLE_DEVICES``
  set to one GPU each (same effect); points then run on ``cuda:0``, the worker's own GPU;
- :func:`connect`: an existing scheduler (``tcp://host:8786``, or a scheduler file);
- :func:`slurm`: a dask-jobqueue ``SLURMCluster`` with one GPU per job (docs/sweeps.md).
"""

from __future__ import annotations

from ..errors import MissingExtraError


def _distributed():
    try:
        import distributed
    except ImportError:
        raise MissingExtraError("warpdem sweep on a Dask cluster", "dask[distributed]", "sweep") from None
    return distributed


def local_cpu(workers: int, dashboard=":0"):
    """(cluster, client): ``workers`` single-threaded worker processes on this machine."""
    distributed = _distributed()
    cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=dashboard, memory_limit=0)
    return cluster, distributed.Client(cluster)


def gpu_worker_specs(gpus: int) -> dict:
    """SpecCluster worker specs: one nanny per GPU, ``CUDA_VISIBLE_DEVICES`` = that GPU, one thread."""
    distributed = _distributed()
    return {f"gpu{i}": {"cls": distributed.Nanny,
                        "options": {"nthreads": 1, "env": {"CUDA_VISIBLE_DEVICES": str(i)}, "memory_limit": 0,
                                    "name": f"gpu{i}", "host": "127.0.0.1"}}
            for i in range(gpus)}


def local_gpu(gpus: int, dashboard=":0"):
    """(cluster, client): one single-threaded worker per GPU, pinned (see the module docstring)."""
    distributed = _distributed()
    try:
        from dask_cuda import LocalCUDACluster
    except ImportError:
        LocalCUDACluster = None
    if LocalCUDACluster is not None:
        cluster = LocalCUDACluster(n_workers=gpus, threads_per_worker=1, dashboard_address=dashboard,
                                   memory_limit=0)
    else:
        scheduler = {"cls": distributed.Scheduler, "options": {"dashboard_address": dashboard, "host": "127.0.0.1"}}
        cluster = distributed.SpecCluster(workers=gpu_worker_specs(gpus), scheduler=scheduler)
    return cluster, distributed.Client(cluster)


def connect(address: str):
    """(None, client) of an existing scheduler: an address, or a path to a scheduler file (.json)."""
    distributed = _distributed()
    if address.endswith(".json"):
        return None, distributed.Client(scheduler_file=address)
    return None, distributed.Client(address)


def slurm_cluster(settings: dict | None = None, **kw):
    """A dask-jobqueue SLURMCluster: one job = one worker process with one GPU and one thread.

    ``settings`` (the sweep file's ``slurm:`` section) and keywords: queue, account, walltime
    ("HH:MM:SS"), cores, memory, gpus (per job, default 1), job_extra (extra #SBATCH lines),
    local_directory, python, lifetime (the worker retires this long before the walltime
    ends; default 5 minutes), job_script_prologue (shell lines, e.g. module loads).
    """
    try:
        from dask_jobqueue import SLURMCluster
    except ImportError:
        raise MissingExtraError("warpdem sweep on SLURM", "dask-jobqueue", "sweep") from None
    s = {**(settings or {}), **kw}
    walltime = s.get("walltime", "04:00:00")
    margin = int(s.get("lifetime_margin_s", 300))
    lifetime = max(walltime_seconds(walltime) - margin, 60)
    gpus = int(s.get("gpus", 1))
    extra = [f"--gres=gpu:{gpus}"] if gpus else []
    extra += list(s.get("job_extra", []))
    return SLURMCluster(
        # one worker thread (cores=1: one point at a time on the job's GPU), job_cpu CPUs for the job
        queue=s.get("queue"), account=s.get("account"), walltime=walltime, cores=1, job_cpu=int(s.get("cores", 4)),
        processes=1, memory=s.get("memory", "32GB"), job_extra_directives=extra,
        worker_extra_args=["--lifetime", f"{lifetime}s", "--lifetime-stagger", "60s"],
        local_directory=s.get("local_directory"), python=s.get("python"),
        job_script_prologue=list(s.get("job_script_prologue", [])), job_name=s.get("job_name", "warpdem-sweep"),
    )


def walltime_seconds(text: str) -> int:
    """SLURM walltime ("MM", "MM:SS", "HH:MM:SS", "D-HH[:MM[:SS]]") in seconds."""
    from ..errors import ConfigError

    try:
        days, _, rest = text.rpartition("-") if "-" in text else ("0", "", text)
        parts = [int(x) for x in rest.split(":")]
        if "-" in text:
            parts += [0] * (3 - len(parts))
            h, m, sec = parts
        elif len(parts) == 1:
            h, m, sec = 0, parts[0], 0
        elif len(parts) == 2:
            h, m, sec = 0, parts[0], parts[1]
        else:
            h, m, sec = parts
        return int(days) * 86400 + h * 3600 + m * 60 + sec
    except ValueError:
        raise ConfigError(f"sweep.slurm.walltime: {text!r} is not a SLURM time (HH:MM:SS or D-HH:MM:SS)") from None


def job_script(settings: dict | None = None, **kw) -> str:
    """The SLURM batch script that :func:`slurm_cluster` submits for each worker job."""
    cluster = slurm_cluster(settings, **kw)
    try:
        return cluster.job_script()
    finally:
        cluster.close()
