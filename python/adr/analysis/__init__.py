"""Study analysis: read study folders, compute the paper's metrics, write the report.

- :mod:`adr.analysis.load`: study folders -> :class:`Study` (with what was missing).
- :mod:`adr.analysis.metrics`: per-target colours, tallies, path length change, time to first
  reach and its t-test.
- :mod:`adr.analysis.figures`: the figures.
- :mod:`adr.analysis.report`: :func:`analyze`, the whole job, and the report files.
"""
