"""Report: matplotlib figures (``figures``) and the self-contained HTML page (``html``)."""

from .html import write_report

__all__ = ["write_report"]
