"""Take-off phase and flight time of a small vibrated mono layer against Gamma, compared with the
completely inelastic ball (docs/validation.md part 1, validation.md section B).

    python tools/flight_scan.py [--gammas 1.5 2 ... 7] [--frequency 60] [--youngs-modulus 1e6]
        [--restitution 0.9 0.5] [--layers 7] [--width 6] [--cycles 7] [--transient 2] [--jobs 2]
        [--csv docs/validation/flight_scan.csv] [--figure docs/img/flight_scan.png] [--series DIR]

The layer: ``layers x width^2`` spheres of 0.16 mm (the paper's mono size and depth, N = 7 by
default) poured into a periodic cell ``width`` diameters wide (random loose gas, free fall, then
a damped settle), then vibrated at each Gamma from that same settled packing, starting at rest
relative to the container (no ramp). Floor contacts and the centre-of-mass height are sampled
``--samples-per-cycle`` times a cycle, with the floor force; flights are the spells with no floor
contact longer than ``--min-flight`` periods (warpdem.inelastic_ball.flights_from_contacts), and
take-offs are also read from the floor force (below 1% of the weight, flights_from_floor_force).
The first ``--transient`` cycles are discarded (except for the first take-off from rest). Phases
are reported in drive periods (phase / 2 pi), with the container at s(t) = b sin(Omega t).

Prints one row per Gamma and the table, writes it as CSV (and every flight to ``*_flights.csv``
beside it) and draws the figure (matplotlib, Agg) with the ball's take-off phases and flight
durations (its attractor after 200 flights, on a grid of 300 Gamma values) as dots.
``--restitution``, ``--youngs-modulus``, ``--frequency``, ``--layers`` change the layer; every
row records them. Several restitutions (``--restitution 0.9 0.5``) give one series each.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

DIAMETER = 1.6e-4   # [m], the paper's mono spheres
ROOT = Path(__file__).resolve().parents[1]
DEFAULT_GAMMAS = (1.5, 2.0, 2.5, 3.0, 3.3, 3.6, 3.9, 4.2, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0)


def gas(width: float, layers: float, *, diameter=DIAMETER, fraction=0.3, seed=1):
    """Random non-overlapping centres [m], (n, 3), of ``round(layers * width^2)`` spheres in a periodic
    cell ``width`` diameters wide, at solid fraction ``fraction`` (random sequential addition)."""
    rng = np.random.default_rng(seed)
    side = width * diameter
    n = int(round(layers * width**2))
    height = n * math.pi / 6 * diameter**3 / fraction / side**2
    out = np.empty((n, 3))
    count = 0
    while count < n:
        trial = np.array([rng.uniform(0, side), rng.uniform(0, side),
                          rng.uniform(0.51, 0.51 + height / diameter) * diameter])
        sep = out[:count] - trial
        sep[:, :2] -= side * np.round(sep[:, :2] / side)
        if count == 0 or np.min(np.einsum("ij,ij->i", sep, sep)) >= (1.02 * diameter) ** 2:
            out[count] = trial
            count += 1
    return out


def base_config(width: float, *, youngs_modulus: float, restitution: float):
    """The periodic cell [m] with the paper's materials except E and e (no vibration section)."""
    side = width * DIAMETER
    inter = {"restitution": restitution}
    return {
        "container": {"size": [side, side, 100 * DIAMETER], "periodic": [True, True], "lid": False},
        "materials": {"particle": {"youngs_modulus": youngs_modulus}},
        "interactions": {"particle_particle": dict(inter), "particle_wall": dict(inter)},
    }


def settled_layer(config, positions, *, fall_speed=0.3, fall_time=0.008, settle_time=0.002):
    """Pour ``positions`` onto the floor (all start falling at ``fall_speed`` [m/s], free fall for
    ``fall_time`` [s], then ``settle_time`` [s] with a 3000 1/s drag); returns ``Simulation.state()``."""
    import warpdem

    v = np.zeros_like(positions)
    v[:, 2] = -fall_speed
    sim = warpdem.Simulation.from_particles(config, positions=positions,
                                            diameters=np.full(len(positions), DIAMETER), velocities=v, device="cpu")
    sim.settle(fall_time, damping_rate=0.0)
    sim.settle(settle_time, damping_rate=3000.0)
    return sim.state()


def vibrate(config, state, *, gamma: float, frequency: float, cycles: float, samples_per_cycle: int = 200):
    """Vibrate the settled ``state`` [m] at ``gamma``, ``frequency`` [Hz] for ``cycles`` periods from rest
    relative to the container; returns sample times [s], floor-contact counts, centre-of-mass heights
    above the floor [m] (container frame), the period [s] and the time step [s]."""
    import warpdem

    cfg = dict(config, vibration={"gamma": gamma, "frequency": frequency})
    sim = warpdem.Simulation.from_particles(cfg, positions=state["position"], diameters=state["diameter"],
                                            device="cpu")
    period = sim.config.vibration.period
    every = max(1, int(round(period / sim.dt / samples_per_cycle)))
    mass = sim.masses
    count = int(round(cycles * period / sim.dt / every))
    t, contacts, com, force = np.empty(count), np.empty(count, dtype=np.int64), np.empty(count), np.empty(count)
    for i in range(count):
        sim.step(every)
        t[i] = sim.time
        contacts[i] = sim.floor_contacts()
        com[i] = float(sim.center_of_mass()[2])
        force[i] = -float(sim.wall_forces()["floor"][2])
    return {"time": t, "floor_contacts": contacts, "floor_force": force, "com": com, "period": period,
            "dt": sim.dt, "n": sim.n, "weight": float(mass.sum()) * sim.config.gravity}


def layer_rebound(config, state, *, speed: float = 0.15):
    """Restitution of the settled layer as a whole: the packing ``state`` lifted 1 um off the floor,
    every sphere moving down at ``speed`` [m/s], gravity off; returns (centre-of-mass velocity after
    the last floor contact / ``speed``, duration of the floor contact [s], steps)."""
    import warpdem

    cfg = dict(config, gravity=0.0)
    pos = state["position"].copy()
    pos[:, 2] += 1e-6
    v = np.zeros_like(pos)
    v[:, 2] = -speed
    # the settled packing keeps its contact overlaps (and a few slow rattlers): accept them
    sim = warpdem.Simulation.from_particles(cfg, positions=pos, diameters=state["diameter"], velocities=v,
                                            device="cpu", overlap_tolerance=1e-2)
    mass = sim.masses
    t_c = math.pi * math.sqrt(mass.min() / (config["materials"]["particle"]["youngs_modulus"] * DIAMETER))
    every = max(1, int(round(t_c / 4 / sim.dt)))
    first = last = None
    while True:
        sim.step(every)
        if sim.floor_contacts() > 0:
            first = sim.time if first is None else first
            last = sim.time
        elif last is not None and sim.time - last > 50 * t_c:
            break
    vz = float(np.dot(mass, sim.state()["velocity"][:, 2]) / mass.sum())
    return vz / speed, last - first, sim.steps


def summarise(series, gamma: float, *, transient: float, min_flight: float = 0.1):
    """Flights after ``transient`` periods (from the floor contacts), their take-off phases [periods]
    by floor contacts and by floor force (< 1% of the weight), the means of the odd and even flights
    [periods] (long first), and the ball's values; returns (row, flights from the contacts)."""
    from warpdem import inelastic_ball as ib

    period = series["period"]
    keep = series["time"] >= transient * period
    t = series["time"][keep]
    f = ib.flights_from_contacts(t, series["floor_contacts"][keep], period, gamma=gamma, min_flight=min_flight)
    ff = ib.flights_from_floor_force(t, series["floor_force"][keep], series["weight"], period, gamma=gamma,
                                     min_flight=min_flight)
    first = ib.flights_from_floor_force(series["time"], series["floor_force"], series["weight"], period,
                                        gamma=gamma, min_flight=min_flight)
    ball = ib.flights(gamma, count=2, transient=300)
    cycles = (t[-1] - t[0]) / period
    nan = float("nan")

    def mean_phase(x):   # mean of phases [periods] clustered around one value (unwrapped)
        return float(np.mean(np.unwrap(x * ib.TWO_PI)) / ib.TWO_PI) % 1.0 if len(x) else nan

    row = {"gamma": gamma, "flights": len(f.duration), "cycles": round(cycles, 3),
           "hops_per_cycle": float(np.sum(f.hops)) / cycles}
    row["first_takeoff_force"] = float(first.start[0]) if len(first.start) and first.start[0] < 1 else nan
    row["takeoff_contacts"] = mean_phase(f.takeoff / ib.TWO_PI)
    row["takeoff_force"] = mean_phase(ff.takeoff / ib.TWO_PI)
    row["takeoff_min"] = float(np.min(f.takeoff / ib.TWO_PI)) if len(f.takeoff) else nan
    row["takeoff_max"] = float(np.max(f.takeoff / ib.TWO_PI)) if len(f.takeoff) else nan
    a, b = f.duration[0::2], f.duration[1::2]
    means = sorted([float(np.mean(a)) if len(a) else nan, float(np.mean(b)) if len(b) else nan], reverse=True)
    row["flight_long"], row["flight_short"] = means
    row["flight_spread"] = float(np.ptp(f.duration)) if len(f.duration) else nan
    bd = sorted(ball.duration[:2], reverse=True)
    row["ball_takeoff"] = ib.takeoff_phase(gamma) / ib.TWO_PI
    row["ball_takeoffs"] = " ".join(f"{x:.4f}" for x in sorted(set(np.round(ball.takeoff / ib.TWO_PI, 4))))
    row["ball_flight_long"], row["ball_flight_short"] = float(bd[0]), float(bd[1])
    return row, f


def run_one(job):
    """One Gamma (a worker process): vibrate, summarise; returns the row and the flights' arrays."""
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING
    config, state, gamma, args = job
    start = time.perf_counter()
    series = vibrate(config, state, gamma=gamma, frequency=args["frequency"], cycles=args["cycles"],
                     samples_per_cycle=args["samples_per_cycle"])
    row, f = summarise(series, gamma, transient=args["transient"], min_flight=args["min_flight"])
    if args.get("series"):
        Path(args["series"]).mkdir(parents=True, exist_ok=True)
        np.savez(Path(args["series"]) / f"series_e{args['restitution']:g}_g{gamma:g}.npz", **series)
    row.update(restitution=args["restitution"], youngs_modulus=args["youngs_modulus"],
               frequency=args["frequency"], particles=series["n"], dt=series["dt"],
               steps_per_cycle=round(series["period"] / series["dt"]), wall_s=round(time.perf_counter() - start, 1))
    return row, {"takeoff": f.takeoff / (2 * math.pi), "duration": f.duration, "start": f.start, "hops": f.hops}


COLUMNS = ["restitution", "gamma", "first_takeoff_force", "ball_takeoff", "takeoff_contacts", "takeoff_force",
           "takeoff_min", "takeoff_max", "ball_takeoffs",
           "flight_long", "flight_short", "flight_spread", "ball_flight_long", "ball_flight_short", "flights",
           "cycles", "hops_per_cycle", "youngs_modulus", "frequency", "particles", "dt", "steps_per_cycle", "wall_s"]


def ball_curves(gammas):
    """The ball's attractor on a Gamma grid: (gamma, take-off phase [periods], flight [periods]) points."""
    from warpdem import inelastic_ball as ib

    pts = []
    for g in gammas:
        f = ib.flights(g, count=4, transient=200)
        for to, du in zip(f.takeoff / ib.TWO_PI, f.duration):
            pts.append((g, to, du))
    return np.array(pts)


def figure(rows, flights, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from warpdem import inelastic_ball as ib

    ball = ball_curves(np.linspace(1.05, 7.2, 300))
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 8), sharex=True)
    ax1.plot(ball[:, 0], ball[:, 1], ".", ms=1.5, color="0.3", label="completely inelastic ball")
    ax2.plot(ball[:, 0], ball[:, 2], ".", ms=1.5, color="0.3", label="completely inelastic ball")
    markers = {0: ("o", "C0"), 1: ("s", "C3"), 2: ("^", "C2")}
    for k, e in enumerate(sorted({r["restitution"] for r in rows}, reverse=True)):
        m, c = markers.get(k, ("x", f"C{k + 3}"))
        label = f"layer, e = {e:g}"
        for r, fl in zip(rows, flights):
            if r["restitution"] != e:
                continue
            x = np.full(len(fl["takeoff"]), r["gamma"]) + (k - 0.5) * 0.04
            ax1.plot(x, fl["takeoff"], m, ms=4, color=c, alpha=0.6, label=label)
            ax2.plot(x, fl["duration"], m, ms=4, color=c, alpha=0.6, label=label)
            label = None
    events = ((ib.gamma_flight_periods(1), "T"), (ib.period_doubling_gamma(), "doubling"),
              (ib.short_flight_vanishing_gamma(), "short ends"), (ib.gamma_flight_periods(2), "2T"))
    for ax in (ax1, ax2):
        for g, _ in events:
            ax.axvline(g, color="0.7", lw=0.8, ls="--")
        ax.grid(alpha=0.3)
    for g, text in events:
        ax1.text(g + 0.03, 0.95, text, fontsize=7, color="0.4", va="top")
    ax1.set_ylabel("take-off phase [periods]")
    ax1.set_ylim(0, 1)
    ax2.set_ylabel("flight time [periods]")
    ax2.set_xlabel(r"$\Gamma = b\Omega^2/g$")
    ax1.legend(loc="upper left", fontsize=8)
    r0 = rows[0]
    ax1.set_title(f"{r0['particles']} spheres of 0.16 mm, periodic, {r0['frequency']:g} Hz, "
                  f"E = {r0['youngs_modulus']:g} Pa", fontsize=9)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def read_tables(path):
    """The rows and flights written by a scan (``path`` and its ``*_flights.csv``), for --replot."""
    def table(p):
        with open(p) as fh:
            return list(csv.DictReader(line for line in fh if not line.startswith("#")))

    rows = [{k: (v if k == "ball_takeoffs" else float(v)) for k, v in r.items()} for r in table(path)]
    for r in rows:
        r["particles"] = int(r["particles"])
    every = table(Path(path).with_name(Path(path).stem + "_flights.csv"))
    flights = []
    for r in rows:
        mine = [f for f in every if float(f["restitution"]) == r["restitution"] and float(f["gamma"]) == r["gamma"]]
        flights.append({k: np.array([float(f[k]) for f in mine]) for k in ("start", "takeoff", "duration", "hops")})
    return rows, flights


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--gammas", type=float, nargs="+", default=list(DEFAULT_GAMMAS))
    parser.add_argument("--restitution", type=float, nargs="+", default=[0.9, 0.5])
    parser.add_argument("--frequency", type=float, default=60.0, help="[Hz]")
    parser.add_argument("--youngs-modulus", type=float, default=1e6, help="[Pa]")
    parser.add_argument("--layers", type=float, default=7.0)
    parser.add_argument("--width", type=float, default=6.0, help="cell edge [diameters]")
    parser.add_argument("--cycles", type=float, default=7.0)
    parser.add_argument("--transient", type=float, default=2.0, help="[periods] discarded")
    parser.add_argument("--samples-per-cycle", type=int, default=200)
    parser.add_argument("--min-flight", type=float, default=0.1, help="[periods]")
    parser.add_argument("--fall-time", type=float, default=0.008, help="[s] free fall of the poured spheres")
    parser.add_argument("--settle-time", type=float, default=0.002, help="[s] damped settle after the fall")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--series", default=None, help="folder for the raw series (npz, one per run)")
    parser.add_argument("--replot", action="store_true",
                        help="only redraw the figure from the CSV tables (--csv and its *_flights.csv)")
    parser.add_argument("--rebound", action="store_true",
                        help="only measure the settled layer's own restitution (dropped at 0.15 m/s, no gravity)")
    parser.add_argument("--csv", default=str(ROOT / "docs/validation/flight_scan.csv"))
    parser.add_argument("--figure", default=str(ROOT / "docs/img/flight_scan.png"))
    args = parser.parse_args(argv)
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING
    start = time.perf_counter()
    if args.replot:
        rows, flights = read_tables(args.csv)
        figure(rows, flights, args.figure)
        print(f"redrew {args.figure} from {args.csv}")
        return
    if args.rebound:
        for e in args.restitution:
            config = base_config(args.width, youngs_modulus=args.youngs_modulus, restitution=e)
            state = settled_layer(config, gas(args.width, args.layers), fall_time=args.fall_time,
                                  settle_time=args.settle_time)
            r, contact, steps = layer_rebound(config, state)
            print(f"e = {e:g}, E = {args.youngs_modulus:g} Pa, {len(state['position'])} spheres: layer restitution "
                  f"{r:.3f}, floor contact {contact * 1e3:.3f} ms, {steps} steps ({time.perf_counter() - start:.0f} s)",
                  flush=True)
        return
    jobs = []
    for e in args.restitution:
        config = base_config(args.width, youngs_modulus=args.youngs_modulus, restitution=e)
        state = settled_layer(config, gas(args.width, args.layers), fall_time=args.fall_time,
                              settle_time=args.settle_time)
        print(f"e = {e:g}: settled {len(state['position'])} spheres, top at "
              f"{state['position'][:, 2].max() / DIAMETER:.2f} d ({time.perf_counter() - start:.0f} s)", flush=True)
        common = dict(vars(args), restitution=e)
        jobs += [(config, state, g, common) for g in args.gammas]
    rows, flights = [], []
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for row, fl in pool.map(run_one, jobs):
            rows.append(row)
            flights.append(fl)
            print(" ".join(f"{k}={row[k]:.4g}" if isinstance(row[k], float) else f"{k}={row[k]}"
                           for k in COLUMNS), flush=True)
    Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
    with open(args.csv, "w", newline="") as fh:
        fh.write(f"# python tools/flight_scan.py {' '.join(sys.argv[1:] if argv is None else argv)}\n")
        fh.write("# phases and flights in drive periods; ball_* = completely inelastic ball "
                 "(warpdem.inelastic_ball); first_takeoff_force: first take-off from rest (floor force < 1% of "
                 "the weight); takeoff_contacts / takeoff_force: mean take-off phase after the transient, from "
                 "the floor contacts / the floor force; takeoff_min/max and flights: from the floor contacts\n")
        writer = csv.DictWriter(fh, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.5g}" if isinstance(v, float) else v) for k, v in row.items()})
    flights_csv = Path(args.csv).with_name(Path(args.csv).stem + "_flights.csv")
    with open(flights_csv, "w", newline="") as fh:
        fh.write("# every flight after the transient (floor contacts): start [periods since t = 0], take-off phase "
                 "[periods], duration [periods], hops (short airborne spells since the previous landing)\n")
        fh.write("restitution,gamma,start,takeoff,duration,hops\n")
        for r, fl in zip(rows, flights):
            for k in range(len(fl["duration"])):
                fh.write(f"{r['restitution']:g},{r['gamma']:g},{fl['start'][k]:.4f},{fl['takeoff'][k]:.4f},"
                         f"{fl['duration'][k]:.4f},{fl['hops'][k]}\n")
    figure(rows, flights, args.figure)
    print()
    print(f"{'e':>4s} {'Gamma':>5s} {'first':>7s} {'contact':>7s} {'force':>7s} {'ball':>13s} "
          f"{'flights (long, short)':>22s} {'ball (long, short)':>19s} {'n':>3s} {'hops/cyc':>8s}")
    for r in rows:
        print(f"{r['restitution']:4.2f} {r['gamma']:5.2f} {r['first_takeoff_force']:7.4f} {r['takeoff_contacts']:7.4f} "
              f"{r['takeoff_force']:7.4f} {r['ball_takeoffs']:>13s} "
              f"{r['flight_long']:10.4f} {r['flight_short']:10.4f}   {r['ball_flight_long']:8.4f} "
              f"{r['ball_flight_short']:8.4f} {r['flights']:3d} {r['hops_per_cycle']:8.2f}")
    print(f"wrote {args.csv}, {flights_csv} and {args.figure} in {time.perf_counter() - start:.0f} s "
          f"({os.cpu_count()} cores, {args.jobs} jobs)")


if __name__ == "__main__":
    main()
