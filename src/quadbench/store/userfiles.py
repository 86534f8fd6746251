"""Reading the files a user names (``--config``, ``--gains``, run files, sweep metadata).

Every read goes through :func:`read_bytes`: the path must be a regular file (a FIFO, a
device such as ``/dev/zero`` or a folder is refused at once, never read: opening uses
``O_NONBLOCK``, so even a FIFO with no writer does not block), no larger than a limit,
and every failure is a :class:`~quadbench.errors.QuadbenchError` naming the file.
:func:`parse_toml` and :func:`parse_json` also refuse documents nested deeper than
:data:`MAX_DEPTH` instead of recursing until the interpreter gives up.
"""

from __future__ import annotations

import json
import os
import stat
import tomllib
from pathlib import Path
from typing import Any

from ..errors import InvalidParameterError, quote

__all__ = ["MAX_DEPTH", "MAX_TEXT_BYTES", "check_regular", "parse_json", "parse_toml",
           "read_bytes", "read_text"]

MAX_TEXT_BYTES = 1 << 20
"""Largest experiment, gains or metadata file read [bytes] (1 MiB; real ones are < 10 kB)."""

MAX_DEPTH = 32
"""Deepest nesting of tables and arrays accepted in a TOML or JSON document."""

_BOM = "\ufeff"


def _describe(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "a special file"


def _open(path: str | Path, what: str) -> int:
    p = str(path)
    try:
        return os.open(p, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except FileNotFoundError:
        raise InvalidParameterError(f"{what} {quote(p)} does not exist") from None
    except OSError as exc:
        raise InvalidParameterError(f"{what} {quote(p)} cannot be read: "
                                    f"{exc.strerror or exc}") from None


def check_regular(path: str | Path, what: str) -> int:
    """Return the size of ``path`` [bytes]; refuse a missing, special or unreadable file."""
    fd = _open(path, what)
    try:
        st = os.fstat(fd)
    finally:
        os.close(fd)
    if not stat.S_ISREG(st.st_mode):
        raise InvalidParameterError(f"{what} {quote(str(path))} is not a regular file "
                                    f"({_describe(st.st_mode)})")
    return int(st.st_size)


def read_bytes(path: str | Path, what: str, limit: int = MAX_TEXT_BYTES) -> bytes:
    """Return the content of the regular file ``path`` (at most ``limit`` bytes).

    Parameters
    ----------
    path : path
        The file.
    what : str
        How messages call it, e.g. ``"config file"``.
    limit : int
        Largest accepted size [bytes].
    """
    fd = _open(path, what)
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise InvalidParameterError(f"{what} {quote(str(path))} is not a regular file "
                                        f"({_describe(st.st_mode)})")
        if st.st_size > limit:
            raise InvalidParameterError(f"{what} {quote(str(path))} is {st.st_size} bytes, "
                                        f"more than the limit of {limit} bytes")
        chunks = []
        total = 0
        while total <= limit:  # the file may grow while it is read: never past the limit
            try:
                data = os.read(fd, min(1 << 16, limit + 1 - total))
            except OSError as exc:
                raise InvalidParameterError(f"{what} {quote(str(path))} cannot be read: "
                                            f"{exc.strerror or exc}") from None
            if not data:
                break
            chunks.append(data)
            total += len(data)
        if total > limit:
            raise InvalidParameterError(f"{what} {quote(str(path))} is larger than the limit "
                                        f"of {limit} bytes")
        return b"".join(chunks)
    finally:
        os.close(fd)


def read_text(path: str | Path, what: str, limit: int = MAX_TEXT_BYTES) -> str:
    """Return the UTF-8 text of the regular file ``path`` (see :func:`read_bytes`)."""
    data = read_bytes(path, what, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidParameterError(f"{what} {quote(str(path))} is not UTF-8 text "
                                    f"(byte {exc.start})") from None


def _depth(doc: Any) -> int:
    # iterative: a deep document must not exhaust the stack here either
    deepest = 0
    stack = [(doc, 0)]
    while stack:
        node, d = stack.pop()
        deepest = max(deepest, d)
        if deepest > MAX_DEPTH:
            break
        if isinstance(node, dict):
            stack.extend((v, d + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, d + 1) for v in node)
    return deepest


def _too_deep(label: str) -> InvalidParameterError:
    return InvalidParameterError(f"{label} is nested more than {MAX_DEPTH} levels deep")


def parse_toml(text: str, label: str) -> dict[str, Any]:
    """Parse TOML text; a syntax error or excessive nesting raises, naming ``label``.

    ``label`` names the document in messages, e.g. ``"config file 'run.toml'"``. A leading
    UTF-8 byte order mark (which some editors write) is not part of the document.
    """
    text = text.removeprefix(_BOM)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidParameterError(f"{label} is not valid TOML: {exc}") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise InvalidParameterError(f"{label} is not valid TOML: {quote(str(exc))}") from None
    except RecursionError:
        raise _too_deep(label) from None
    if _depth(doc) > MAX_DEPTH:
        raise _too_deep(label)
    return doc


def parse_json(text: str, label: str) -> Any:
    """Parse JSON text; a syntax error or excessive nesting raises, naming ``label``.

    A leading UTF-8 byte order mark is not part of the document.
    """
    text = text.removeprefix(_BOM)
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InvalidParameterError(f"{label} is not valid JSON: {exc}") from None
    except ValueError as exc:
        raise InvalidParameterError(f"{label} is not valid JSON: {quote(str(exc))}") from None
    except RecursionError:
        raise _too_deep(label) from None
    if _depth(doc) > MAX_DEPTH:
        raise _too_deep(label)
    return doc
