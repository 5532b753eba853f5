"""Accuracy of the pattern analysis on synthetic noisy, lit and random height fields.

    python tools/analysis_accuracy.py [--trials 20] [--before PATH]

Cases (fixed seeds): stripes, squares and hexagons at a grain-scale resolution (one cell per
grain diameter d, wavelength 4.5-8 d), in a periodic box of 64 d (on the Fourier grid for
stripes and squares, off it for hexagons) and a walled box of 64 d (any orientation), at white
surface noise of 0.05 and 0.3 of the pattern amplitude; walled hexagons of 28 d (4.5
wavelengths); the same patterns as photographs (grey levels, 30% brightness ramp and 15%
vignette); "wavy stripes with defects" (phase noise, dislocations, a weak cross-roll, grain
roughness); flat layers (roughness 0.03 d and 0.2 d, and a lit flat photograph); and random
fields (white and band-limited, periodic and walled). Printed per case: label accuracy, the
wavelength error (median / worst, on every field), node recovery (found / true nodes, median
and worst, and the fraction of true nodes found within lambda/4), and for random and flat
fields the fraction labelled as a pattern. Node counts are over nodes at least lambda/2 inside the
box, the truth being the maxima of the noise-free field.

``--before PATH``: also run the analysis as it was (a copy of the old ``warpdem/analysis``
package at PATH/oldanalysis, as analyze called it: flat_rms 0.05 d, nodes with window lambda/2,
no smoothing) for before/after numbers.
"""

from __future__ import annotations

import argparse
import importlib
import sys

import numpy as np

from warpdem.analysis import HeightField, find_nodes, height_field_from_image
from warpdem.analysis.pattern import analyze_field

D = 1e-3  # grain diameter [m]
AMP = 1.0 * D  # pattern amplitude (peak) [m]
PATTERNS = ("stripes", "squares", "hexagons", "mixed")


def wave_field(kind, n, lam, *, periodic, rng, on_grid):
    """Unit-amplitude pattern (max ~1) on an n x n grid of cells of size D; lam in cells."""
    x = np.arange(n) + 0.5
    X, Y = np.meshgrid(x, x)
    k = n / lam  # cycles per box
    if periodic and on_grid and kind != "hexagons":
        for _ in range(100):
            a, b = rng.integers(-int(k) - 1, int(k) + 2, 2)
            if abs(np.hypot(a, b) - k) < 0.7 and (a, b) != (0, 0):
                break
        vecs = [(a, b)] if kind == "stripes" else [(a, b), (-b, a)]
    else:
        t0 = rng.uniform(0, np.pi)
        angles = {"stripes": [0], "squares": [0, 90], "hexagons": [0, 120, 240]}[kind]
        vecs = [(k * np.cos(t0 + np.deg2rad(t)), k * np.sin(t0 + np.deg2rad(t))) for t in angles]
    phases = rng.uniform(0, 2 * np.pi, len(vecs)) if kind != "hexagons" else np.zeros(3) + rng.uniform(0, 2 * np.pi)
    if kind == "hexagons":  # keep the three phases summing to zero: peaks on a triangular lattice
        phases = np.array([phases[0], -phases[0], 0.0])
    z = sum(np.cos(2 * np.pi * (a * X + b * Y) / n + p) for (a, b), p in zip(vecs, phases)) / len(vecs)
    lam_true = n / np.hypot(*vecs[0])
    return z, lam_true


def wavy_stripes(n, lam, rng, *, roughness=0.2, cross=0.3, phase_noise=1.0, dislocations=2):
    """Stripes with a smooth random phase field (correlation length ~2.5 lambda, ``phase_noise``
    rad rms), ``dislocations`` phase singularities (stripe ends), a weak cross-roll (amplitude
    ``cross``, with its own phase noise) and white grain roughness."""
    x = np.arange(n) + 0.5
    X, Y = np.meshgrid(x, x)
    t0 = rng.uniform(0, np.pi)
    k = 1.0 / lam
    u = X * np.cos(t0) + Y * np.sin(t0)
    v = -X * np.sin(t0) + Y * np.cos(t0)
    phase = phase_noise * smooth_noise(n, 2.5 * lam, rng)
    phase2 = phase_noise * smooth_noise(n, 2.5 * lam, rng)
    for _ in range(dislocations):  # a phase singularity: a stripe ends
        cx, cy = rng.uniform(0.2 * n, 0.8 * n, 2)
        phase = phase + rng.choice([-1, 1]) * np.arctan2(Y - cy, X - cx)
    z = np.cos(2 * np.pi * k * u + phase) + cross * np.cos(2 * np.pi * k * v + phase2)
    z = z / (1 + cross)
    return z + roughness * rng.normal(size=z.shape), lam


def smooth_noise(n, scale, rng):
    """Unit-rms Gaussian random field smoothed over ``scale`` cells."""
    f = np.hypot(*np.meshgrid(np.fft.fftfreq(n), np.fft.fftfreq(n)))
    z = np.real(np.fft.ifft2(np.fft.fft2(rng.normal(size=(n, n))) * np.exp(-0.5 * (f * scale) ** 2)))
    return z / z.std()


def lighting(n):
    x = np.linspace(-1, 1, n)
    X, Y = np.meshgrid(x, x)
    return (1 + 0.15 * X) * (1 - 0.15 * (X**2 + Y**2) / 2)  # 30% ramp end to end, 15% vignette at the corners


def bandlimited(n, rng, k0, width):
    f = np.fft.fftfreq(n) * n
    K = np.hypot(*np.meshgrid(f, f))
    shape = np.exp(-0.5 * ((K - k0) / width) ** 2)
    return np.real(np.fft.ifft2(np.fft.fft2(rng.normal(size=(n, n))) * shape))


class New:
    name = "after"

    @staticmethod
    def analyse(hf, diameter):
        r = analyze_field(hf, diameter=diameter)
        return r.symmetry.label, r.spectrum.wavelength, r.nodes

    @staticmethod
    def field(z, n, periodic):
        return HeightField.from_array(z, (n * D, n * D), (periodic, periodic), diameter=D)

    @staticmethod
    def photo(grey, n):
        return height_field_from_image(grey, (n * D, n * D), z_range=(0.0, 2 * D), diameter=D)


class Old:
    name = "before"

    def __init__(self, path):
        sys.path.insert(0, path)
        self.m = importlib.import_module("oldanalysis")

    def analyse(self, hf, diameter):
        spec = self.m.radial_spectrum(hf)
        sym = self.m.symmetry(spec, rms=float(hf.z.std()), flat_rms=0.05 * diameter)
        nodes = self.m.find_nodes(hf, min_separation=0.5 * spec.wavelength, prominence=0.5) \
            if np.isfinite(spec.wavelength) else np.zeros((0, 2))
        return sym.label, spec.wavelength, nodes

    def field(self, z, n, periodic):
        return self.m.HeightField(z=np.asarray(z, float), spacing=(D, D), lengths=(n * D, n * D),
                                  periodic=(periodic, periodic))

    def photo(self, grey, n):
        return self.m.height_field_from_image(grey, (n * D, n * D), z_range=(0.0, 2 * D))


def node_recovery(found, true, lam, box):
    """found / true node counts, and the fraction of true nodes with a found node within lambda/4,
    both over the nodes at least lambda/2 inside the box (peaks cut by a wall, or by the seam of a
    periodic box that an off-grid hexagonal pattern does not fit, are not counted)."""
    inside = lambda p: p[np.all((p >= 0.5 * lam) & (p <= box - 0.5 * lam), axis=1)]  # noqa: E731
    true_in = inside(true)
    if len(true_in) == 0:
        return np.nan, np.nan
    if len(found) == 0:
        return 0.0, 0.0
    dist = np.linalg.norm(true_in[:, None, :] - found[None, :, :], axis=2).min(axis=1)
    return len(inside(found)) / len(true_in), float(np.mean(dist <= 0.25 * lam))


def pattern_case(impl, kind, *, periodic, noise, trials, seed, n=64, photo=False, lam_range=(4.5, 8.0)):
    rng = np.random.default_rng(seed)
    right, errors, ratios, matched = 0, [], [], []
    for _ in range(trials):
        lam = rng.uniform(*lam_range)
        z, lam_true = wave_field(kind, n, lam, periodic=periodic, rng=rng, on_grid=True)
        clean = New.field(AMP * z + 3 * D, n, periodic)
        true = find_nodes(clean, min_separation=0.5 * lam_true * D, smooth=0.0, prominence=0.5) \
            if kind != "stripes" else np.zeros((0, 2))
        noisy = z + noise * rng.normal(size=z.shape)
        if photo:
            grey = np.clip((0.5 + 0.25 * noisy) * lighting(n), 0, 1)
            hf = impl.photo(grey, n)
        else:
            hf = impl.field(AMP * noisy + 3 * D, n, periodic)
        label, wavelength, nodes = impl.analyse(hf, D)
        right += label == kind
        errors.append(abs(wavelength / (lam_true * D) - 1))
        if kind != "stripes":
            r, m = node_recovery(np.asarray(nodes).reshape(-1, 2), true, lam_true * D, n * D)
            ratios.append(r)
            matched.append(m)
    return right / trials, errors, ratios, matched


def fraction_pattern(impl, make, trials, seed):
    rng = np.random.default_rng(seed)
    labels = [impl.analyse(make(rng), D)[0] for _ in range(trials)]
    return np.mean([lab in PATTERNS for lab in labels]), labels


def report(impl, trials):
    print(f"== {impl.name}")
    print(f"{'case':44s} {'labels right':>12s} {'lambda err med/max':>19s} {'nodes found/true med [min,max]':>31s} {'true found':>10s}")
    cases = []
    for periodic in (True, False):
        for noise in (0.05, 0.3):
            for kind in ("stripes", "squares", "hexagons"):
                cases.append((f"{'periodic' if periodic else 'walled'} {kind} noise {noise}",
                              dict(kind=kind, periodic=periodic, noise=noise)))
    for noise in (0.05, 0.3):
        cases.append((f"walled hexagons 28 d (4.5 lambda) noise {noise}",
                      dict(kind="hexagons", periodic=False, noise=noise, n=28, lam_range=(6.2, 6.2))))
    for noise in (0.05, 0.3):
        for kind in ("stripes", "squares", "hexagons"):
            cases.append((f"photo (ramp+vignette) {kind} noise {noise}",
                          dict(kind=kind, periodic=False, noise=noise, photo=True)))
    for i, (name, kw) in enumerate(cases):
        acc, err, ratio, matched = pattern_case(impl, trials=trials, seed=100 + i, **kw)
        nodes = (f"{np.median(ratio):.2f} [{np.min(ratio):.2f}, {np.max(ratio):.2f}]" if ratio else "-")
        true_found = f"{np.min(matched):.2f}" if matched else "-"
        print(f"{name:44s} {acc:12.0%} {np.median(err):9.1%} / {np.max(err):6.1%} {nodes:>31s} {true_found:>10s}")
    n = 64
    randoms = {
        "white noise periodic": lambda r: impl.field(AMP * r.normal(size=(n, n)) + 3 * D, n, True),
        "white noise walled": lambda r: impl.field(AMP * r.normal(size=(n, n)) + 3 * D, n, False),
        "band-limited (k 6-12/box) periodic": lambda r: impl.field(
            AMP * _unit(bandlimited(n, r, r.uniform(6, 12), 1.5)) + 3 * D, n, True),
        "band-limited (k 6-12/box) walled": lambda r: impl.field(
            AMP * _unit(bandlimited(n, r, r.uniform(6, 12), 1.5)) + 3 * D, n, False),
        "band-limited low-pass walled": lambda r: impl.field(
            AMP * _unit(bandlimited(n, r, 0, 6)) + 3 * D, n, False),
    }
    for i, (name, make) in enumerate(randoms.items()):
        frac, _ = fraction_pattern(impl, make, 5 * trials, 500 + i)
        print(f"random: {name:36s} labelled a pattern {frac:6.1%} of {5 * trials}")
    flats = {
        "flat layer, roughness 0.03 d": lambda r: impl.field(0.03 * D * r.normal(size=(n, n)) + 3 * D, n, True),
        "flat layer, roughness 0.2 d": lambda r: impl.field(0.2 * D * r.normal(size=(n, n)) + 3 * D, n, True),
        "flat photo (ramp+vignette, noise 0.05)": lambda r: impl.photo(
            np.clip(0.5 * lighting(n) + 0.05 * r.normal(size=(n, n)) * 0.25, 0, 1), n),
    }
    for i, (name, make) in enumerate(flats.items()):
        _, labels = fraction_pattern(impl, make, trials, 600 + i)
        print(f"flat: {name:38s} labelled flat {np.mean([lab == 'flat' for lab in labels]):6.1%} of {trials}")
    for periodic in (True, False):
        rng = np.random.default_rng(700 + periodic)
        labels, errs = [], []
        for _ in range(5 * trials):
            z, lam = wavy_stripes(n, rng.uniform(4.5, 8.0), rng, roughness=rng.uniform(0.1, 0.3),
                                  cross=rng.uniform(0.2, 0.4), phase_noise=rng.uniform(0.5, 1.5),
                                  dislocations=int(rng.integers(0, 4)))
            label, wavelength, _ = impl.analyse(impl.field(AMP * z + 3 * D, n, periodic), D)
            labels.append(label)
            errs.append(abs(wavelength / (lam * D) - 1))
        print(f"wavy stripes with defects ({'periodic' if periodic else 'walled'}), {5 * trials} fields: "
              f"stripes {np.mean([lab == 'stripes' for lab in labels]):.0%}, "
              f"mixed {np.mean([lab == 'mixed' for lab in labels]):.0%}, "
              f"squares {np.mean([lab == 'squares' for lab in labels]):.0%}; "
              f"lambda err median {np.median(errs):.1%}, worst {np.max(errs):.1%} "
              f"(worst of those labelled stripes {np.max([e for e, lab in zip(errs, labels) if lab == 'stripes']):.1%})")


def _unit(z):
    return z / z.std()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--before", metavar="PATH", help="folder holding the old package as oldanalysis/")
    args = ap.parse_args(argv)
    if args.before:
        report(Old(args.before), args.trials)
    report(New, args.trials)


if __name__ == "__main__":
    main()
