"""The analysis revision: a whole number, raised by every change that changes what the analysis
writes for the same run folder: ``warpdem.analysis`` (a label, a wavelength, a temporal
response) or the sweep's result row (``warpdem.sweep.results.point_row``).

A sweep keeps the revision each point's result row was made with (``point.json``,
``analysis_revision``); a rerun of the sweep analyses a finished point again, without running it,
when its revision is another than this one (older, as a rule), so a sweep's tables follow an
analysis fix.

History (docs/analysis.md has the details):

1. everything up to 2026-12-18 (points without ``analysis_revision`` count as 1);
2. 2026-12-18, session 12: temporal responses of landings in drive cycles (``landing_interval``),
   so a layer landing every other cycle that inverts at each landing reads f/4, not f/2;
3. 2026-12-18, session 13: the sweep row's collision-frequency and dissipated-power peaks over
   the cycles from the analysis's ``from_cycle`` on (they took every cycle from cycle 1);
4. 2026-12-18, session 13: those peaks with each sample in the cycle of its interval's midpoint,
   and the run's last cycle counted when whole.
"""

#: The current analysis revision.
REVISION = 4
