"""The calibration of warpdem.analysis.local_order (docs/analysis.md "Local order").

    python tools/local_order_calibration.py [--samples 100]

Model fields on an 80 x 80 grid of 16-cell wavelengths (5 across, as the CPU pattern runs):
Swift-Hohenberg stripes (nearly straight at t = 100, a young labyrinth at t = 30) and hexagons
under white noise of 0, 2 and 4 times their rms, random fields of a ring spectrum; then the tails
of the random fields over ``--samples`` seeds (coherence at ring widths 0.2 and 0.1 k0, the size of
the triad skewness at 0.1 and 0.3 k0, twice as many), and stripes and random fields in a box of
12 wavelengths (192 x 192), where the surrogates can tell a labyrinth from random phases. The same
generators make the fields of tests/test_local_order.py. About 2 minutes on one core.
``--walled``: the same kinds of field cut from larger periodic ones by the walls of an 80 x 80
box, analysed as walled (docs/analysis.md "Local order", walled boxes).
"""

from __future__ import annotations

import argparse

import numpy as np

from warpdem.analysis.heightfield import HeightField
from warpdem.analysis.local_order import field_order, local_order, triad_skewness
from warpdem.analysis.spectrum import radial_spectrum

N, WAVELENGTH = 80, 16.0  # cells


def field(z, periodic=True) -> HeightField:
    """A HeightField of one unit per cell."""
    return HeightField.from_array(z, (z.shape[1] * 1.0, z.shape[0] * 1.0), periodic)


def _wavenumbers(n):
    k = np.fft.fftfreq(n, 1.0)
    return np.meshgrid(k, k)


def swift_hohenberg(r, g, time, seed, n=N, wavelength=WAVELENGTH, dt=0.1):
    """u of du/dt = r u - (1 + del^2 / k0^2)^2 u + g u^2 - u^3 from small noise (semi-implicit,
    periodic): stripes and labyrinths for g = 0, hexagons for g = 1 at small r. Unit rms."""
    rng = np.random.default_rng(seed)
    kx, ky = _wavenumbers(n)
    linear = r - (1 - (np.hypot(kx, ky) * wavelength) ** 2) ** 2
    u = 0.1 * rng.standard_normal((n, n))
    for _ in range(int(round(time / dt))):
        u = np.fft.ifft2((np.fft.fft2(u) + dt * np.fft.fft2(g * u**2 - u**3)) / (1 - dt * linear)).real
    return u / u.std()


def random_ring(seed, n=128, wavelength=WAVELENGTH, width=0.1):
    """Gaussian noise filtered to a ring |k| = 1 / wavelength of relative width ``width``: random
    phases. Unit rms."""
    kx, ky = _wavenumbers(n)
    ring = np.exp(-0.5 * ((np.hypot(kx, ky) * wavelength - 1) / width) ** 2)
    z = np.fft.ifft2(ring * np.fft.fft2(np.random.default_rng(seed).standard_normal((n, n)))).real
    return z / z.std()


def _row(name, orders):
    def span(values, fmt="{:.2f}"):
        lo, hi = min(values), max(values)
        return fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}-{fmt.format(hi)}"

    print(f"{name:34s} band {span([o.band_fraction for o in orders])}  coherence {span([o.coherence for o in orders])}"
          f"  ratio {span([o.ratio for o in orders])}  skewness {span([o.skewness for o in orders])}"
          f"  z {span([o.skewness_z for o in orders], '{:.1f}')}  {sorted({o.verdict for o in orders})}")


def walled(z, n=N) -> HeightField:
    """The centre n x n of a larger periodic model field, as a walled (non-periodic) HeightField:
    a pattern cut by the box's walls, not one that fits it."""
    y0, x0 = (z.shape[0] - n) // 2, (z.shape[1] - n) // 2
    return field(z[y0:y0 + n, x0:x0 + n], periodic=False)


def walled_rows(samples: int):
    """The calibration's fields cut from 112 x 112 periodic ones (7 wavelengths) to 80 x 80 and
    analysed as walled boxes: the coherence pads by reflection and leaves a one-window margin out;
    the skewness and the surrogates use the unwindowed transform."""
    big = 112
    for noise in (0.0, 2.0):
        for name, (r, g, t, seeds) in {"stripes t = 100": (0.3, 0.0, 100.0, (1, 2)),
                                       "labyrinth t = 30": (0.3, 0.0, 30.0, (1, 2)),
                                       "hexagons t = 300": (0.1, 1.0, 300.0, (1, 2, 3))}.items():
            rng = np.random.default_rng(7)
            orders = [field_order(walled(swift_hohenberg(r, g, t, s, n=big) + noise * rng.standard_normal((big, big))),
                                  seed=s) for s in seeds]
            _row(f"walled {name}, noise {noise:g}x", orders)
    _row("walled random ring 0.2 k0, seeds 0-5",
         [field_order(walled(random_ring(s, n=big, width=0.2)), seed=s) for s in range(6)])
    for width in (0.2, 0.1):
        c = [local_order(f, radial_spectrum(f).wavelength).median
             for f in (walled(random_ring(s, n=big, width=width)) for s in range(samples))]
        print(f"walled random ring {width:g} k0, {samples} seeds: coherence median {np.median(c):.3f}, "
              f"99th percentile {np.percentile(c, 99):.3f}, largest {max(c):.3f}")
    s = [abs(triad_skewness(f, radial_spectrum(f).wavelength))
         for f in (walled(random_ring(k, n=big, width=0.1)) for k in range(samples))]
    print(f"walled random ring 0.1 k0, {samples} seeds: |triad skewness| 99th percentile "
          f"{np.percentile(s, 99):.3f}, largest {max(s):.3f}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--samples", type=int, default=100)
    p.add_argument("--walled", action="store_true", help="the same fields cut by walls (walled boxes) instead")
    args = p.parse_args(argv)
    if args.walled:
        walled_rows(args.samples)
        return 0
    for noise in (0.0, 2.0, 4.0):
        for name, (r, g, t, seeds) in {"stripes t = 100": (0.3, 0.0, 100.0, (1, 2)),
                                       "labyrinth t = 30": (0.3, 0.0, 30.0, (1, 2)),
                                       "hexagons t = 300": (0.1, 1.0, 300.0, (1, 2, 3))}.items():
            rng = np.random.default_rng(7)
            orders = [field_order(field(swift_hohenberg(r, g, t, s) + noise * rng.standard_normal((N, N))), seed=s)
                      for s in seeds]
            _row(f"{name}, noise {noise:g}x", orders)
    _row("random ring 0.2 k0, seeds 0-5", [field_order(field(random_ring(s, n=N, width=0.2)), seed=s) for s in range(6)])
    for width in (0.2, 0.1):
        c = [local_order(f, radial_spectrum(f).wavelength).median
             for f in (field(random_ring(s, n=N, width=width)) for s in range(args.samples))]
        print(f"random ring {width:g} k0, {args.samples} seeds: coherence median {np.median(c):.3f}, "
              f"99th percentile {np.percentile(c, 99):.3f}, largest {max(c):.3f}")
    for width in (0.1, 0.3):
        s = [abs(triad_skewness(f, radial_spectrum(f).wavelength))
             for f in (field(random_ring(k, n=N, width=width)) for k in range(2 * args.samples))]
        print(f"random ring {width:g} k0, {2 * args.samples} seeds: |triad skewness| 99th percentile "
              f"{np.percentile(s, 99):.3f}, largest {max(s):.3f}")
    big = 192
    _row("12 wavelengths: labyrinth t = 100", [field_order(field(swift_hohenberg(0.3, 0.0, 100.0, s, n=big)), seed=s)
                                               for s in (1, 2)])
    _row("12 wavelengths: random ring 0.1 k0", [field_order(field(random_ring(s, n=big)), seed=s) for s in range(4)])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
