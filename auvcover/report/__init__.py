"""Reports of recorded missions: error statistics, coverage of the true surface, figures,
``report.json`` and ``report.html``, and CI gates (paper §7, Fig. 1).

``report(log, world_mesh=...) -> Report`` does the work; :func:`write_report` writes it;
:func:`evaluate_gates` checks ``--fail-if`` expressions against ``report.doc``.
"""

from .config import CameraConfig, CoverageConfig, FigureConfig, ReportConfig
from .core import Report, planned_band, report, surveyed_area
from .gates import GateResult, evaluate_gates, parse_gate
from .output import FORMATS, report_json, write_report

__all__ = [
    "CameraConfig",
    "CoverageConfig",
    "FigureConfig",
    "ReportConfig",
    "Report",
    "report",
    "planned_band",
    "surveyed_area",
    "GateResult",
    "evaluate_gates",
    "parse_gate",
    "FORMATS",
    "report_json",
    "write_report",
]
