"""The analysis revision: a whole number, raised by every change to ``warpdem.analysis`` that
changes what it writes for the same run folder (a label, a wavelength, a temporal response).

A sweep keeps the revision each point's result row was made with (``point.json``,
``analysis_revision``); a rerun of the sweep analyses a finished point again, without running it,
when its revision is older than this one, so a sweep's tables follow an analysis fix.

History (docs/analysis.md has the details):

1. everything up to 2026-12-18 (points without ``analysis_revision`` count as 1);
2. 2026-12-18, session 12: temporal responses of landings in drive cycles (``landing_interval``),
   so a layer landing every other cycle that inverts at each landing reads f/4, not f/2.
"""

#: The current analysis revision.
REVISION = 2
