"""Faster PDF font embedding: subset copies of the fonts without their layout tables.

The static figures' PDFs embed their fonts as TrueType (Type 42, as publishers ask).
Matplotlib subsets each font with fontTools for every PDF, and most of that time goes to
the OpenType layout tables (GSUB, GPOS, GDEF: ligatures, kerning pairs, glyph classes),
which a PDF never uses: its text is placed glyph by glyph. :func:`lean_pdf_fonts`
makes Matplotlib subset a copy of the font without those tables instead (same glyphs,
same glyph numbers, same outlines and metrics), built once into quadbench's cache folder.
About 0.2 s less per PDF figure.

It wraps a private Matplotlib function (``backends._backend_pdf_ps.get_glyphs_subset``);
with a Matplotlib that lacks it, or a font that cannot be copied, PDFs are written as
Matplotlib writes them.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["LAYOUT_TABLES", "lean_pdf_fonts"]

LAYOUT_TABLES = ("GSUB", "GPOS", "GDEF")
"""Tables left out of the copies: text shaping, not glyphs."""

_COPIES: dict[tuple[str, int], str] = {}


def _lean_copy(path: str, face: int) -> str:
    """Return the path of ``path``'s face ``face`` without :data:`LAYOUT_TABLES`."""
    key = (path, face)
    if key not in _COPIES:
        from fontTools.ttLib import TTFont

        from .._jit.numbacache import cache_root

        data = Path(path).read_bytes()
        digest = hashlib.sha256(data + face.to_bytes(4, "little")).hexdigest()[:16]
        folder = cache_root() / "fonts"
        target = folder / f"{Path(path).stem}-{face}-{digest}.ttf"
        if not target.exists():
            folder.mkdir(parents=True, exist_ok=True)
            font = TTFont(path, fontNumber=face)
            for tag in LAYOUT_TABLES:
                if tag in font:
                    del font[tag]
            tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
            font.save(str(tmp))
            os.replace(tmp, target)  # another process may have written the same copy
        _COPIES[key] = str(target)
    return _COPIES[key]


@contextmanager
def lean_pdf_fonts() -> Iterator[None]:
    """Within: PDFs embed subsets of the fonts' lean copies (see the module docstring).

    Swaps a module attribute of Matplotlib: do not save PDFs from other threads meanwhile
    (quadbench draws its figures in worker processes).
    """
    try:
        from matplotlib.backends import _backend_pdf_ps as pdfps
    except ImportError:
        yield
        return
    original = getattr(pdfps, "get_glyphs_subset", None)
    if original is None:
        yield
        return

    def subset(fontfile: Any, glyphs: Any) -> Any:
        face = int(getattr(fontfile, "face_index", 0))
        try:
            lean = _lean_copy(str(fontfile), face)
            arg = type(fontfile)(lean, face) if hasattr(fontfile, "face_index") else lean
        except Exception:  # any trouble with the copy: Matplotlib's own way
            return original(fontfile, glyphs)
        return original(arg, glyphs)

    pdfps.get_glyphs_subset = subset
    try:
        yield
    finally:
        pdfps.get_glyphs_subset = original
