"""Does a run's surface alternate from landing to landing (f/2) or repeat (f), or neither?

    python tools/export_heightfields.py RUN_DIR hf.npz && python tools/landing_correlation.py hf.npz [--last 50]

Reads the height fields of ``tools/export_heightfields.py`` (robust surface), keeps the last
``--last`` landing frames (one per flight) and passes them to
``warpdem.analysis.temporal_response``, smoothed to the pattern's scale as ``warpdem analyze``
does (``pattern_smoothing``: a Gaussian of 1/8 of the spectral-peak wavelength; ``--raw``: none):
the median normalised correlation of the mean-removed surface with the one 1, 2 and 4 landings
later (an f/2 pattern gives about -1 and +1, a pattern in step with the drive +1 and +1, no
pattern about 0 and 0) and its label in drive cycles (the landings' spacing from their times,
``landing_interval``: a layer that lands every other cycle and inverts reads f/4); also the
surface rms in largest diameters.
"""

from __future__ import annotations

import argparse

import numpy as np

from warpdem.analysis import landing_interval, temporal_response
from warpdem.analysis.heightfield import HeightField
from warpdem.analysis.temporal import pattern_smoothing


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("heightfields")
    parser.add_argument("--last", type=int, default=50)
    parser.add_argument("--raw", action="store_true", help="correlate the fields unsmoothed")
    args = parser.parse_args(argv)
    data = np.load(args.heightfields)
    landing = data["kind"] == 1
    z = np.asarray(data["z_robust"][landing], dtype=float)[-args.last:]
    cycles_per_frame = landing_interval(np.asarray(data["time"][landing], float)[-args.last:] * float(data["frequency"]))
    periodic = tuple(bool(p) for p in data["periodic"])
    fields = [HeightField.from_array(f, tuple(data["lengths"]), periodic) for f in z]
    sigma = 0.0 if args.raw else pattern_smoothing(fields)
    r = temporal_response(list(z), smooth=sigma, periodic=periodic, cycles_per_frame=cycles_per_frame)
    spacing = "no whole number of cycles" if cycles_per_frame is None else f"{cycles_per_frame} cycles"
    rms = float((z - z.mean(axis=(1, 2), keepdims=True)).std(axis=(1, 2)).mean())
    print(f"last {len(z)} landings: correlation lag 1 {r.lag1:+.3f}, lag 2 {r.lag2:+.3f}, lag 4 {r.lag4:+.3f} "
          f"({r.label}; landings {spacing} apart; smoothed over {sigma:.2f} cells); surface rms {rms / float(data['diameter']):.3f} d")


if __name__ == "__main__":
    main()
