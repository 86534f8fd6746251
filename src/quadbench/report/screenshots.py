"""Screenshots of a report's sections, taken in headless Chromium (the README's pictures).

``quadbench screenshots REPORT --out DIR`` opens ``REPORT/report.html``, waits until every
interactive figure is drawn, and writes one PNG per section in :data:`SECTIONS`: the top of
the paper section (one controller's figure set) and the top of the comparison section.
Each picture is clipped to a fixed height and scaled down, so it is small enough to keep
in the repository.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import QuadbenchError
from ..store.atomic import atomic_write_bytes
from .browser import Browser

__all__ = ["SECTIONS", "Section", "take_screenshots"]


@dataclass(frozen=True)
class Section:
    """One picture: from the element ``start`` (a CSS selector) down ``height`` CSS px."""

    name: str
    start: str
    height: int


SECTIONS = (
    # smc's figure set: the reference over the states and the chattering band with its mean
    Section("report-paper", "#paper-smc", 1000),
    # the controller toggles, the breaking bars and RMSE against the scale
    Section("report-comparison", "#comparison", 1240),
)
"""The README's two screenshots."""

_DONE = "document.body.getAttribute('data-figures-done') === 'true'"


def take_screenshots(report: Path, out: Path, width: int = 1280, scale: float = 0.75,
                     sections: tuple[Section, ...] = SECTIONS,
                     executable: str | None = None) -> list[Path]:
    """Write one PNG per section of ``report`` (a folder or its ``report.html``) into ``out``.

    Parameters
    ----------
    report : Path
        Report folder (``quadbench paper --out``) or the HTML file itself.
    out : Path
        Folder for ``<section name>.png`` (created).
    width : int
        Viewport width [CSS px]: the page is laid out as on a screen this wide.
    scale : float
        Pixels per CSS px in the pictures (0.75: a 1280 px page gives 960 px images).
    sections : tuple of Section
        What to take.
    executable : str or None
        Chromium to use (default: :func:`quadbench.report.browser.find_chromium`).

    Returns
    -------
    list of Path
        The files written.
    """
    page = report / "report.html" if report.is_dir() else report
    if not page.is_file():
        raise QuadbenchError(f"{report}: no report.html (write one with quadbench paper)")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    with Browser(executable, width=width, height=900) as b:
        b.open(page, wait_for=_DONE)
        # the figures' tool bars are for a reader's mouse, not for a picture; tables off the
        # screen are laid out lazily (content-visibility), a picture of the page needs them
        b.eval("document.head.insertAdjacentHTML('beforeend', "
               "'<style>.modebar-container{display:none!important}"
               ".tw{content-visibility:visible!important}</style>')")
        rendered = b.eval("document.body.getAttribute('data-figures-rendered')") or "0/0"
        done, total = rendered.split("/")
        if done != total:
            raise QuadbenchError(f"{page}: only {rendered} figures rendered")
        for s in sections:
            top = b.eval(f"(function () {{ var el = document.querySelector({s.start!r}); "
                         "return el ? el.getBoundingClientRect().top + window.scrollY : null; "
                         "})()")
            if top is None:
                raise QuadbenchError(f"{page}: no element {s.start!r} (a quick report?)")
            full = b.eval("document.documentElement.scrollHeight")
            clip = {"x": 0.0, "y": max(float(top) - 8.0, 0.0), "width": float(width),
                    "height": float(min(s.height, full - top + 8))}
            png = b.screenshot(clip, scale=scale)
            path = out / f"{s.name}.png"
            atomic_write_bytes(path, png)
            written.append(path)
    return written
