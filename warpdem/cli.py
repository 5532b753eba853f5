"""Command line: ``warpdem run CONFIG``, ``run --resume DIR``, ``check CONFIG``, ``analyze RUN_DIR``,
``render RUN_DIR``, ``report RUN_DIR``, ``export RUN_DIR``, ``bench``.

Exit status: 0 success, 1 simulation or checkpoint error, 2 usage or configuration error.
Errors are one line on stderr; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
from pathlib import Path

from .errors import ConfigError, ParticleInputError, WarpdemError


def _parser():
    p = argparse.ArgumentParser(prog="warpdem", description="DEM of vibrated granular layers on NVIDIA Warp")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a YAML config, or resume a run folder")
    run.add_argument("config", nargs="?", help="YAML config file")
    run.add_argument("--resume", metavar="RUN_DIR", help="continue the run in RUN_DIR from its last checkpoint")
    run.add_argument("--out", help="run folder (default: runs/<name>)")
    run.add_argument("--device", help='"cpu" or "cuda:0" (overrides the config)')
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a config key")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    check = sub.add_parser("check", help="validate a config and print its derived quantities")
    check.add_argument("config")
    check.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    analyze = sub.add_parser("analyze", help="pattern and segregation analysis of a run folder")
    analyze.add_argument("run_dir")
    analyze.add_argument("--frames", choices=["landing", "phase", "all"], default="landing")
    analyze.add_argument("--resolution", type=int, default=None, help="height-field cells along x")
    render = sub.add_parser("render", help="off-screen PNG renders of a run's frames")
    render.add_argument("run_dir")
    render.add_argument("--frames", choices=["landing", "phase", "all", "last"], default="last")
    render.add_argument("--view", nargs="+", choices=["top", "side", "3d"], default=["top"])
    render.add_argument("--pixels", type=int, default=1024)
    report = sub.add_parser("report", help="self-contained HTML + Markdown report of a run folder")
    report.add_argument("run_dir")
    report.add_argument("--pixels", type=int, default=600)
    export = sub.add_parser("export", help="self-contained copy of a run's trajectory (H5MD + XDMF), no frames/ needed")
    export.add_argument("run_dir")
    export.add_argument("--out", default=None, help="output folder (default: RUN_DIR/export)")
    sub.add_parser("bench", help="throughput benchmark (see warpdem-bench --help)", add_help=False)
    return p


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["bench"]:
        from .bench import main as bench_main

        bench_main(argv[1:])
        return 0
    parser = _parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
    if getattr(args, "quiet", False):
        logging.getLogger("warpdem").setLevel(logging.WARNING)
    try:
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
        if args.command == "analyze":
            from .analysis.run import analyze_run

            folder = analyze_run(args.run_dir, resolution=args.resolution, frames=args.frames)
            print(f"analysis written: {folder}")
            return 0
        return _run(args, parser)
    except (ConfigError, ParticleInputError) as exc:
        if args.debug:
            raise
        print(f"warpdem: error: {exc}", file=sys.stderr)
        return 2
    except (WarpdemError, OSError) as exc:
        if args.debug:
            raise
        print(f"warpdem: error: {exc}", file=sys.stderr)
        return 1


def _quiet_warp():
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING


def _run(args, parser):
    from .config import load_config
    from .driver import Run

    _quiet_warp()
    if args.resume:
        if args.config:
            parser.error("give either CONFIG or --resume RUN_DIR, not both")
        run = Run.resume(args.resume, device=args.device, quiet=args.quiet, overrides=args.set)
    else:
        if not args.config:
            parser.error("give a CONFIG file or --resume RUN_DIR")
        config = load_config(args.config, args.set)
        out = Path(args.out) if args.out else Path("runs") / config.name
        run = Run(config, out, device=args.device, quiet=args.quiet)
    folder = run.execute()
    print(f"run finished: {run.writer.path}")
    return 0


def _render(args):
    import numpy as np

    from .h5md import Trajectory
    from .render import FrameRenderer

    run_dir = Path(args.run_dir)
    out = run_dir / "renders"
    out.mkdir(exist_ok=True)
    with Trajectory(run_dir) as traj:
        kind = traj.kind
        frames = {"landing": np.flatnonzero(kind == 1), "phase": np.flatnonzero(kind == 0),
                  "all": np.arange(len(kind)), "last": np.arange(len(kind))[-1:]}[args.frames]
        d, edges = traj.diameter, traj.edges
        renderer = FrameRenderer(pixels=args.pixels)
        for k in frames:
            x = traj.positions[k]
            for view in args.view:
                path = out / f"frame_{k:05d}_{view}.png"
                renderer.render(x, d, edges, view=view, path=path)
                print(path)
        renderer.close()
    return 0


def _check(args):
    import numpy as np

    from .config import load_config
    from .layers import particles_from_config
    from .materials import (
        contact_duration,
        particle_stiffness,
        series,
        shortest_contact_duration,
        sphere_mass,
        wall_loading_stiffness,
    )
    from .neighbors import estimate_capacity
    from .simulation import state_bytes

    config = load_config(args.config, args.set)
    p = particles_from_config(config)
    d = p["diameters"]
    vib = config.vibration
    g = config.gravity
    sizes, counts = np.unique(d, return_counts=True)
    layers = config.particles.get("layers")
    # layer depth h = sum N_i d_i is defined for lattice layers; for a particle file, the
    # height of a dense packing of the same volume (random close packing, 0.64) on the floor
    area = config.box.lengths[0] * config.box.lengths[1]
    h = sum(item["diameter"] * item["count"] for item in layers) if layers else \
        float(np.sum(np.pi / 6 * d**3)) / (0.64 * area)
    t_c = shortest_contact_duration(d, config.particle_material, config.wall_material)
    dt = config.time.dt or config.time.dt_fraction * t_c
    skin = config.neighbors.skin or 0.2 * d.min()
    cap = config.neighbors.capacity or estimate_capacity(d, skin)
    n = len(d)
    mem = state_bytes(n, cap, config.particle_particle.has_rolling_resistance,
                      config.particle_wall.has_rolling_resistance)
    lines = [f"config {args.config}: valid", f"particles        {n}"]
    pm, wm = config.particle_material, config.wall_material
    for size, count in zip(sizes, counts):
        m = sphere_mass(size, pm.density)
        t_pp = contact_duration(m / 2, series(particle_stiffness(size, pm), particle_stiffness(size, pm)))
        t_pw = contact_duration(m, wall_loading_stiffness(size, pm, wm))
        lines.append(f"  d = {size * 1e3:.4g} mm   {count:8d}   contact time pp {t_pp:.3g} s, wall {t_pw:.3g} s")
    lines += [
        f"layer depth h    {h * 1e3:.4g} mm   " + ("(sum N_i d_i)" if layers else "(volume / (0.64 area))"),
        f"N = h/d_max      {h / d.max():.3g}",
        f"amplitude b      {vib.amplitude * 1e3:.4g} mm",
        f"Gamma            {vib.gamma(g) if g > 0 else float('nan'):.4g}",
        f"frequency f      {vib.frequency:.4g} Hz",
        f"f* = f sqrt(h/g) {vib.frequency * math.sqrt(h / g) if g > 0 else float('nan'):.4g}",
        f"zeta = d/b       {d.max() / vib.amplitude if vib.amplitude > 0 else float('inf'):.4g}",
        f"contact time t_c {t_c:.4g} s (shortest)",
        f"time step dt     {dt:.4g} s ({dt / t_c:.3g} t_c)",
        f"steps per cycle  {vib.period / dt:.4g}" if vib.frequency > 0 else "steps per cycle  - (no vibration)",
        f"skin, capacity   {skin * 1e6:.3g} um, {cap} partners per particle",
        f"device memory    ~{mem / 2**20:.0f} MiB for state and contact tables",
    ]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
