"""Study analysis: read study folders, compute the paper's metrics, write the report.

- :mod:`adr.analysis.load`: study folders -> :class:`Study` (with what was missing).
- :mod:`adr.analysis.metrics`: per-target colours, tallies, path length change, time to first
  reach and its t-test.
- :mod:`adr.analysis.figures`: the figures.
- :mod:`adr.analysis.report`: :func:`analyze`, the whole job, and the report files.
"""

from adr.analysis.load import Problem, Study, find_studies, load_study
from adr.analysis.metrics import ParticipantAnalysis, analyse_study, colour
from adr.analysis.report import Report, analyze, tally_table_text

__all__ = [
    "ParticipantAnalysis",
    "Problem",
    "Report",
    "Study",
    "analyse_study",
    "analyze",
    "colour",
    "find_studies",
    "load_study",
    "tally_table_text",
]
