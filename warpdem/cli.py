"""Command line: ``warpdem run CONFIG``, ``run --resume DIR``, ``check CONFIG``, ``analyze RUN_DIR``,
``render RUN_DIR``, ``report RUN_DIR``, ``export RUN_DIR``, ``sweep SWEEP.yaml``, ``bench``.

Exit status: 0 success, 1 simulation or checkpoint error, 2 usage or configuration error.
Errors are one line on stderr; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
import threading
from pathlib import Path

from .errors import ConfigError, MissingExtraError, ParticleInputError, WarpdemError


def _common_flags(parser, suppress):
    """--debug and --quiet, accepted before and after the subcommand."""
    default = argparse.SUPPRESS if suppress else False
    parser.add_argument("--debug", action="store_true", default=default, help="show tracebacks")
    parser.add_argument("-q", "--quiet", action="store_true", default=default,
                        help="only warnings and errors (no progress, no INFO lines)")


def _bounded_int(low, high):
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value} is outside {low}-{high}")
        return value

    return parse


def _drive_cycles(text):
    """A number of drive cycles >= 0 (argparse type)."""
    from .analysis.run import check_from_cycle

    try:
        return check_from_cycle(float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of drive cycles >= 0") from None


def _parser():
    from ._version import __version__

    p = argparse.ArgumentParser(prog="warpdem", description="DEM of vibrated granular layers on NVIDIA Warp")
    p.add_argument("--version", action="version", version=f"warpdem {__version__}")
    _common_flags(p, suppress=False)
    sub = p.add_subparsers(dest="command", required=True)
    common = argparse.ArgumentParser(add_help=False)
    _common_flags(common, suppress=True)
    run = sub.add_parser("run", parents=[common], help="run a YAML config, or resume a run folder")
    run.add_argument("config", nargs="?", help="YAML config file")
    run.add_argument("--resume", metavar="RUN_DIR", help="continue the run in RUN_DIR from its last checkpoint")
    run.add_argument("--out", help="run folder (default: runs/<name>)")
    run.add_argument("--device", help='"cpu" or "cuda:0" (overrides the config)')
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    check = sub.add_parser("check", parents=[common], help="validate a config and print its derived quantities")
    check.add_argument("config")
    check.add_argument("--device", help='"cpu" or "cuda:0" (overrides the config)')
    check.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    analyze = sub.add_parser("analyze", parents=[common], help="pattern and segregation analysis of a run folder")
    analyze.add_argument("run_dir")
    analyze.add_argument("--frames", choices=["landing", "phase", "all"], default="landing")
    analyze.add_argument("--resolution", type=_bounded_int(8, 4096), default=None,
                         help="height-field cells along x (8-4096; default: box edge / largest diameter)")
    analyze.add_argument("--from-cycle", type=_drive_cycles, default=0.0, metavar="C",
                         help="summary (labels, medians, temporal response) over the frames from drive "
                              "cycle C on; the tables keep every frame (default 0)")
    render = sub.add_parser("render", parents=[common], help="off-screen PNG renders of a run's frames")
    render.add_argument("run_dir")
    render.add_argument("--frames", choices=["landing", "phase", "all", "last"], default="last")
    render.add_argument("--view", nargs="+", choices=["top", "side", "3d"], default=["top"])
    render.add_argument("--pixels", type=_bounded_int(16, 8192), default=1024, help="longer image side (16-8192)")
    render.add_argument("--movie", action="store_true",
                        help="write renders/movie.mp4 (GIF without ffmpeg): top view of the frames "
                             "(--frames; default all), fixed colour scale, time stamps")
    report = sub.add_parser("report", parents=[common], help="self-contained HTML + Markdown report of a run folder")
    report.add_argument("run_dir")
    report.add_argument("--pixels", type=_bounded_int(16, 8192), default=600)
    export = sub.add_parser("export", parents=[common], help="self-contained copy of a run's trajectory (H5MD + XDMF), no frames/ needed")
    export.add_argument("run_dir")
    export.add_argument("--out", default=None, help="output folder (default: RUN_DIR/export)")
    sweep = sub.add_parser("sweep", parents=[common], help="run a parameter sweep (docs/sweeps.md)")
    sweep.add_argument("sweep", metavar="SWEEP.yaml")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (or scheduler file)")
    where.add_argument("--local-gpus", type=int, metavar="N", help="a local cluster of N workers, one per GPU")
    where.add_argument("--workers", type=int, metavar="N", help="a local cluster of N CPU workers")
    where.add_argument("--slurm", type=int, metavar="JOBS", help="SLURM jobs via dask-jobqueue (one GPU each)")
    sweep.add_argument("--out", help="sweep folder (default: sweeps/<name>)")
    sweep.add_argument("--device", help="device of every point (overrides the sweep file and configs)")
    sweep.add_argument("--dry-run", action="store_true", help="list the points and exit")
    sweep.add_argument("--job-script", action="store_true", help="print the SLURM job script and exit")
    sub.add_parser("bench", help="throughput benchmark (see warpdem-bench --help)", add_help=False)
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    if command == "bench":  # bench has its own parser; the global flags may stand anywhere
        from .bench import main as bench_main

        flags = {"--quiet", "-q", "--debug"}
        _console_logging(quiet=bool(flags & set(argv) - {"--debug"}))
        rest = [a for a in argv if a not in flags]
        bench_main(rest[rest.index("bench") + 1:])
        return 0
    parser = _parser()
    args = parser.parse_args(argv)
    _console_logging(quiet=args.quiet)
    _quiet_warp(debug=args.debug)
    try:
        if args.command in ("analyze", "render", "report", "export"):
            _require_run_dir(args.run_dir)
        if args.command == "check":
            return _check(args)
        if args.command == "render":
            return _render(args)
        if args.command == "report":
            from .report import write_report

            print(f"report written: {write_report(args.run_dir, pixels=args.pixels)}")
            return 0
        if args.command == "export":
            from .export import export_run

            print(f"exported: {export_run(args.run_dir, args.out)}")
            return 0
        if args.command == "sweep":
            from .sweep.run import main as sweep_main

            return sweep_main(args)
        if args.command == "analyze":
            from .analysis.run import analyze_run

            folder = analyze_run(args.run_dir, resolution=args.resolution, frames=args.frames,
                                 from_cycle=args.from_cycle)
            print(f"analysis written: {folder}")
            return 0
        return _run(args, parser)
    except (ConfigError, ParticleInputError, MissingExtraError) as exc:
        if args.debug:
            raise
        print(f"warpdem: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        if args.debug:
            raise
        hint = ""
        if args.command == "run":
            folder = args.resume or args.out or "runs/<name>"
            hint = f"; continue from the last checkpoint with: warpdem run --resume {folder}"
        terminated = isinstance(exc, Terminated)
        print(f"warpdem: {'terminated (SIGTERM)' if terminated else 'interrupted'}{hint}", file=sys.stderr)
        return 143 if terminated else 130
    except (WarpdemError, OSError) as exc:
        if args.debug:
            raise
        print(f"warpdem: error: {exc}", file=sys.stderr)
        return 1


def _console_logging(quiet: bool):
    """INFO lines (WARNING with --quiet) of the 'warpdem' loggers on stderr; set once, here only."""
    root = logging.getLogger()
    handler = next((h for h in root.handlers if isinstance(h, _ConsoleHandler)), None)
    if handler is None:  # on the root logger, for warpdem's records only: other loggers keep theirs
        handler = _ConsoleHandler()
        handler.setFormatter(logging.Formatter("%(message)s"))
        handler.addFilter(logging.Filter("warpdem"))
        root.addHandler(handler)
    handler.setLevel(logging.WARNING if quiet else logging.INFO)
    logging.getLogger("warpdem").setLevel(logging.INFO)


class _ConsoleHandler(logging.StreamHandler):
    """Writes to whatever sys.stderr is at the time of each message (not the one at creation)."""

    def __init__(self):
        super().__init__(sys.stderr)

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


def _require_run_dir(run_dir):
    path = Path(run_dir)
    if not path.is_dir():
        raise ConfigError(f"run folder not found: {path}" + ("" if path.exists() else
                          " (give the folder that `warpdem run` wrote, e.g. runs/<name>)"))


def _quiet_warp(debug=False):
    """No Warp start-up banner (its kernel-cache and device lines) unless --debug."""
    import warp as wp

    if not debug:
        wp.config.log_level = wp.LOG_WARNING


class Terminated(KeyboardInterrupt):
    """SIGTERM (what a batch system sends at the end of a job's walltime), handled as Ctrl-C is:
    the run logs where it stopped and closes its files; ``warpdem run --resume`` continues it."""


def _raise_terminated(signum, frame):
    raise Terminated()


def _run(args, parser):
    if threading.current_thread() is not threading.main_thread():  # only the main thread takes signals
        return _start_run(args, parser)
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        return _start_run(args, parser)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _start_run(args, parser):
    from .config import load_config
    from .driver import Run

    if args.resume:
        if args.config:
            parser.error("give either CONFIG or --resume RUN_DIR, not both")
        if args.out:
            parser.error("--out does not apply to --resume: the run continues in RUN_DIR")
        run = Run.resume(args.resume, device=args.device, quiet=args.quiet, overrides=args.set)
    else:
        if not args.config:
            parser.error("give a CONFIG file or --resume RUN_DIR")
        config = load_config(args.config, args.set)
        out = Path(args.out) if args.out else Path("runs") / config.name
        run = Run(config, out, device=args.device, quiet=args.quiet)
    run.execute()
    print(f"run finished: {run.writer.path}")
    return 0


def _render(args):
    import numpy as np

    from .h5md import Trajectory
    from .render import FrameRenderer

    run_dir = Path(args.run_dir)
    if args.movie:
        from .movie import write_movie

        print(write_movie(run_dir, frames="all" if args.frames == "last" else args.frames, pixels=args.pixels))
        return 0
    with Trajectory(run_dir) as traj:
        kind = traj.kind
        frames = {"landing": np.flatnonzero(kind == 1), "phase": np.flatnonzero(kind == 0),
                  "all": np.arange(len(kind)), "last": np.arange(len(kind))[-1:]}[args.frames]
        if len(frames) == 0:
            raise ConfigError(f"{run_dir} has no {args.frames} frames (--frames all, phase, landing or last)")
        d, edges = traj.diameter, traj.edges
        renderer = FrameRenderer(pixels=args.pixels)  # before the folder: no pyvista, no empty renders/
        out = run_dir / "renders"
        out.mkdir(exist_ok=True)
        for k in frames:
            x = traj.positions[k]
            for view in args.view:
                path = out / f"frame_{k:05d}_{view}.png"
                renderer.render(x, d, edges, view=view, path=path)
                print(path)
        renderer.close()
    return 0


def _check(args):
    """Validate a config for `run` (run length, device, memory) and print its derived quantities."""
    from .budget import device_free_bytes, human_seconds, preflight, resolve_device
    from .config import load_config
    from .materials import contact_duration, particle_stiffness, series, sphere_mass, wall_loading_stiffness

    config = load_config(args.config, args.set)
    device = args.device or config.device
    est, _ = preflight(config, device, require_device=False)  # all that run checks but the device
    try:
        resolved, device_note = resolve_device(device, est), ""
    except ConfigError as exc:  # a config for another machine is still a valid config
        resolved, device_note = None, f"device           not here: {exc}"
    vib, g = config.vibration, config.gravity
    layers = config.particles.get("layers")
    # layer depth h = sum N_i d_i is defined for lattice layers; for a particle file, the
    # height of a dense packing of the same volume (random close packing, 0.64) on the floor
    area = config.box.lengths[0] * config.box.lengths[1]
    volume = sum(math.pi / 6 * d**3 * c for d, c in zip(est.sizes, est.counts))
    h = sum(item["diameter"] * item["count"] for item in layers) if layers else volume / (0.64 * area)
    d_max = max(est.sizes)
    lines = [f"config {args.config}: valid", f"particles        {est.particles}"]
    pm, wm = config.particle_material, config.wall_material
    for size, count in zip(est.sizes, est.counts):
        m = sphere_mass(size, pm.density)
        t_pp = contact_duration(m / 2, series(particle_stiffness(size, pm), particle_stiffness(size, pm)))
        t_pw = contact_duration(m, wall_loading_stiffness(size, pm, wm))
        lines.append(f"  d = {size * 1e3:.4g} mm   {count:8d}   contact time pp {t_pp:.3g} s, wall {t_pw:.3g} s")
    free = device_free_bytes(resolved) if resolved else None
    memory = (f"at most ~{est.device_bytes / 2**20:.0f} MiB for state and contact tables (every particle with as many "
              f"partners as the densest packing gives)")
    if free is not None:
        memory += f" ({free / 2**20:.0f} MiB free on {resolved})"
    lines += [
        f"layer depth h    {h * 1e3:.4g} mm   " + ("(sum N_i d_i)" if layers else "(volume / (0.64 area))"),
        f"N = h/d_max      {h / d_max:.3g}",
        f"amplitude b      {vib.amplitude * 1e3:.4g} mm",
        f"Gamma            {vib.gamma(g) if g > 0 else float('nan'):.4g}",
        f"frequency f      {vib.frequency:.4g} Hz",
        f"f* = f sqrt(h/g) {vib.frequency * math.sqrt(h / g) if g > 0 else float('nan'):.4g}",
        f"zeta = d/b       {d_max / vib.amplitude if vib.amplitude > 0 else float('inf'):.4g}",
        f"contact time t_c {est.contact_time:.4g} s (shortest)",
        f"time step dt     {est.dt:.4g} s ({est.dt / est.contact_time:.3g} t_c)",
        f"steps per cycle  {vib.period / est.dt:.4g}" if vib.frequency > 0 else "steps per cycle  - (no vibration)",
        f"run length       {est.steps} steps",
        f"skin, capacity   {est.skin * 1e6:.3g} um, contact rows of {est.start_capacity} slots, longer ones "
        f"in a spill pool grown as needed (at most ~{est.capacity} partners in the densest packing)",
        f"device memory    {memory}",
        device_note or f"device           {resolved}" + (
            f"; on the CPU about {human_seconds(est.cpu_seconds)}" if resolved == "cpu" else ""),
    ]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
