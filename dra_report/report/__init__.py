"""Hazard reports: what the report shows, gathered, drawn and rendered.

The report follows the ISO 12100 risk-assessment process: limits of the machinery, method,
hazard identification, risk estimation, risk evaluation, audit trail. Presentation only:

* :mod:`~dra_report.report.context` gathers the numbers computed elsewhere (parameters,
  assessments, catalog) into plain data, one module per section;
* :mod:`~dra_report.report.figures` draws the figures (one module per family);
* :mod:`~dra_report.report.snapshot` recomputes the geometry of chosen frames for them;
* :mod:`~dra_report.report.render` renders the templates (``templates/report.html.j2`` and
  its section partials in ``templates/report/``) to HTML and PDF.
"""

from __future__ import annotations

from dra_report.report.context import (
    INDICATOR_TITLES,
    ReportMeta,
    build_context,
    common_context,
    document_id,
)
from dra_report.report.render import (
    REPORT_TEMPLATE,
    RefusedURL,
    RenderedReport,
    Timings,
    check_url,
    render_html,
    render_pdf_document,
    safe_url_fetcher,
    template_environment,
    write_comparison_report,
    write_pdf,
    write_report,
    write_sweep_report,
)

__all__ = [
    "INDICATOR_TITLES",
    "REPORT_TEMPLATE",
    "RefusedURL",
    "RenderedReport",
    "ReportMeta",
    "Timings",
    "build_context",
    "check_url",
    "common_context",
    "document_id",
    "render_html",
    "render_pdf_document",
    "safe_url_fetcher",
    "template_environment",
    "write_comparison_report",
    "write_pdf",
    "write_report",
    "write_sweep_report",
]
