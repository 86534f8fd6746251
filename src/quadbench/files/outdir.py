"""Output folders: one writer at a time, and a manifest of every file quadbench wrote.

``paper``, ``sweep`` and ``tune`` write into a folder the user names (``--out``), which may
also hold the user's own files (``--out .`` in a thesis folder). The rules:

- **Only our files are touched.** ``_quadbench-manifest.json`` lists every file and
  folder the command wrote there (and file-name patterns, such as a sweep's
  ``chunk-NNNNNN.parquet``). ``--force`` removes or replaces only those. Any other file
  is *foreign*: it is never deleted, overwritten or moved; a foreign file with the name of
  an output is a reason to refuse (exit 2), before anything is computed.
- **One writer per folder.** :class:`OutputDir` holds an exclusive ``fcntl.flock`` on
  ``_quadbench.lock`` for the whole command; the kernel releases it when the process
  dies, even by ``kill -9``. A second process refuses at once, naming the holder's PID.
- **Checked before anything runs.** :func:`preflight` refuses a path that is a file, a
  broken link or a loop of links, too long, or in a folder that cannot be written,
  without writing.
- A symbolic link as ``--out`` is resolved: the files go to the folder it points to and
  the link itself is left as it is (nothing is renamed over it).
- **The manifest is not trusted.** It is a file anyone can edit, so every path read from
  it is checked before it counts as ours: it must be relative and canonical (no ``..``,
  no ``.``, no absolute path), its resolved parent must be inside the folder's real path
  (a symbolic link is never followed out of it), it must be a name the command writes
  (:data:`OUTPUTS`), and what is there must be a regular file (a folder, for a listed
  folder), not a link. An entry failing this is dropped from the manifest and never
  deleted; the check is made again just before anything is deleted.
- **No child keeps the lock.** A process forked while a folder is held (the report's
  figure workers) closes its copy of the lock's descriptor at once
  (``os.register_at_fork``), so a parent killed with ``kill -9`` leaves the folder free
  even while such a child still runs.

Names starting with ``_`` are skipped by Parquet dataset readers (pyarrow, pandas), so the
lock and the manifest never disturb a sweep dataset.
"""

from __future__ import annotations

import errno
import fcntl
import fnmatch
import json
import os
import shutil
import socket
import stat
import time
from collections.abc import Iterable
from pathlib import Path, PurePosixPath
from typing import Any

from ..errors import InvalidParameterError, OutputError, ResourceError, quote
from ..store.atomic import atomic_write_text

__all__ = ["LOCK_NAME", "MANIFEST_NAME", "OUTPUTS", "OutputDir", "preflight", "preflight_file"]

LOCK_NAME = "_quadbench.lock"
MANIFEST_NAME = "_quadbench-manifest.json"
_NAME_MAX = 255
_PATH_MAX = 4096

OUTPUTS: dict[str, tuple[str, ...]] = {
    # quadbench.workflows.paper.PAPER_FILES, figures/ and the scratch folder
    "paper": ("report.html", "metrics.csv", "metrics.json", "figures", "figures/*.png",
              "figures/*.svg", "figures/*.pdf", "_quadbench-partial"),
    # quadbench.experiments.dataset: META, SUMMARY, the legacy names and the chunks
    "sweep": ("_sweep.json", "_summary.html", "sweep.json", "summary.html",
              "chunk-[0-9][0-9][0-9][0-9][0-9][0-9].parquet"),
    # quadbench.workflows.tune: GAINS_FILE and STUDY_FILES
    "tune": ("gains.toml", "study.db", "study.db-journal", "study.db-wal", "study.db-shm"),
}
"""``fnmatch`` patterns of every path (relative to the folder) each command writes.

A manifest entry outside its command's patterns is not trusted (see the module
docstring); a command not listed here accepts any checked path.
"""


def _check_names(text: str, flag: str) -> None:
    absolute = os.path.abspath(text)
    if len(os.fsencode(absolute)) >= _PATH_MAX:
        raise InvalidParameterError(f"{flag} {quote(text)}: the path is longer than "
                                    f"{_PATH_MAX} bytes")
    for part in Path(absolute).parts:
        if len(os.fsencode(part)) > _NAME_MAX:
            raise InvalidParameterError(f"{flag} {quote(text)}: the name {quote(part)} is "
                                        f"longer than {_NAME_MAX} bytes")


def _writable(folder: Path, flag: str, text: str) -> None:
    try:
        st = os.statvfs(folder)
    except OSError as exc:
        raise InvalidParameterError(f"{flag} {quote(text)}: {str(folder)!r} cannot be used: "
                                    f"{exc.strerror}") from None
    if st.f_flag & os.ST_RDONLY:
        raise InvalidParameterError(f"{flag} {quote(text)}: {str(folder)!r} is on a read-only "
                                    "file system")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InvalidParameterError(f"{flag} {quote(text)}: the folder {str(folder)!r} is not "
                                    "writable")


def _check_links(p: Path, flag: str, text: str) -> None:
    """Refuse a path that is (or passes through) a symbolic link loop, or a broken link."""
    try:
        os.stat(p)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise InvalidParameterError(f"{flag} {quote(text)} is (or passes through) a loop "
                                        "of symbolic links") from None
        if p.is_symlink():
            raise InvalidParameterError(f"{flag} {quote(text)} is a broken symbolic "
                                        "link") from None
    except ValueError:  # a NUL byte
        raise InvalidParameterError(f"{flag} {quote(text)}: the path holds a NUL "
                                    "character") from None


def preflight(path: str | Path, flag: str = "--out") -> Path:
    """Check that ``path`` can be an output folder and return its resolved real path.

    Nothing is written. Refused: an empty name, names over the system limits, a broken
    symbolic link or a loop of them, an existing non-folder, and a folder (or the nearest
    existing parent of a new one) that is read-only.
    """
    text = str(path)
    if not text:
        raise InvalidParameterError(f"{flag}: empty path")
    _check_names(text, flag)
    p = Path(text)
    _check_links(p, flag, text)
    real = Path(os.path.realpath(p))
    if real.exists():
        if not real.is_dir():
            raise InvalidParameterError(f"{flag} {quote(text)} exists and is not a folder")
        _writable(real, flag, text)
        return real
    anc = real.parent
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise InvalidParameterError(f"{flag} {quote(text)}: {str(anc)!r} is not a folder")
    _writable(anc, flag, text)
    return real


def preflight_file(path: str | Path, flag: str, force: bool, suffixes: Iterable[str]) -> Path:
    """Check that a single output file can be written at ``path``; return it (absolute).

    Refused before any work: a wrong suffix, a name over the limits, a broken symbolic
    link or a loop of them, a missing or read-only folder, an existing folder at
    ``path``, and an existing file unless ``force`` (then it is replaced atomically when
    the output is complete).
    """
    text = str(path)
    sfx = tuple(suffixes)
    p = Path(text)
    if p.suffix.lower() not in sfx:
        raise InvalidParameterError(f"{flag} {quote(text)}: the suffix must be one of "
                                    f"{', '.join(sfx)}")
    _check_names(text, flag)
    _check_links(p, flag, text)
    if len(os.fsencode(p.name)) > _NAME_MAX - 24:  # room for the temporary file's name
        raise InvalidParameterError(f"{flag} {quote(text)}: the file name is longer than "
                                    f"{_NAME_MAX - 24} bytes")
    absolute = Path(os.path.abspath(text))
    if absolute.is_dir():
        raise InvalidParameterError(f"{flag} {quote(text)} is a folder; give a file name")
    folder = absolute.parent
    if not folder.is_dir():
        raise InvalidParameterError(f"{flag} {quote(text)}: the folder {str(folder)!r} does "
                                    "not exist")
    _writable(folder, flag, text)
    if absolute.exists() or absolute.is_symlink():
        if not absolute.is_file():
            raise InvalidParameterError(f"{flag} {quote(text)} exists and is not a regular "
                                        "file")
        if not force:
            raise InvalidParameterError(f"{flag} {quote(text)} exists; use --force to "
                                        "replace it")
    return absolute


class OutputDir:
    """An output folder held by this process (use as a context manager).

    Parameters
    ----------
    path : path
        The folder (created if missing, with its parents); resolve it first with
        :func:`preflight`.
    command : str
        The command writing it (``"paper"``, ``"sweep"``, ``"tune"``), recorded in the
        manifest; a folder written by another command is refused.
    patterns : iterable of str
        ``fnmatch`` patterns of file names this command owns by name (e.g. sweep chunks).
    flag : str
        Option name used in messages.
    """

    def __init__(self, path: str | Path, command: str, *, patterns: Iterable[str] = (),
                 flag: str = "--out") -> None:
        self.path = Path(path)
        self.command = command
        self.flag = flag
        self.patterns = tuple(patterns)
        self.files: set[str] = set()
        self.dirs: set[str] = set()
        self.complete = False
        self._fd: int | None = None
        self._pid = os.getpid()  # the process that holds the lock
        self._created: list[Path] = []
        self._had_manifest = False
        self._outputs = OUTPUTS.get(command)

    # -- locking ---------------------------------------------------------------
    def __enter__(self) -> OutputDir:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        """Create the folder if needed, take the lock and read the manifest."""
        missing = []
        p = self.path
        while not p.exists() and p != p.parent:
            missing.append(p)
            p = p.parent
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"{self.flag} {quote(str(self.path))} cannot be created: "
                              f"{exc.strerror}") from None
        self._created = missing  # innermost first
        try:
            self._lock()
            self._load()
        except BaseException:
            self._unlock()
            self._remove_created()
            raise

    def _lock(self) -> None:
        lock = self.path / LOCK_NAME
        for _ in range(20):  # the file may be replaced under us by a finishing holder
            try:
                fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
            except OSError as exc:
                raise OutputError(f"{self.flag} {quote(str(self.path))}: cannot create the lock "
                                  f"file: {exc.strerror}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                holder = _read_holder(fd)
                os.close(fd)
                if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise ResourceError(
                        f"{self.flag} {quote(str(self.path))} is in use by another quadbench "
                        f"process ({holder}); wait for it to finish or choose another "
                        f"{self.flag}") from None
                raise OutputError(f"{self.flag} {quote(str(self.path))}: cannot lock: "
                                  f"{exc.strerror}") from None
            try:
                same = os.fstat(fd).st_ino == os.stat(lock).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # a finishing holder removed it between our open and lock: retry
                os.close(fd)
                continue
            info = {"pid": os.getpid(), "host": socket.gethostname(), "command": self.command,
                    "since": time.strftime("%Y-%m-%d %H:%M:%S")}
            os.ftruncate(fd, 0)
            os.write(fd, json.dumps(info).encode())
            self._fd = fd
            self._pid = os.getpid()
            _LOCK_FDS.add(fd)
            return
        raise OutputError(f"{self.flag} {quote(str(self.path))}: cannot take the lock")

    def _unlock(self) -> None:
        if self._fd is None:
            return
        if self._pid != os.getpid():  # a forked child's copy: the lock is its parent's
            self._fd = None
            return
        _LOCK_FDS.discard(self._fd)
        try:
            os.unlink(self.path / LOCK_NAME)  # while still held: see the inode check
        except OSError:
            pass
        os.close(self._fd)
        self._fd = None

    def _remove_created(self) -> None:
        for d in self._created:
            try:
                d.rmdir()  # only if empty
            except OSError:
                break

    def close(self) -> None:
        """Release the lock; a folder this process created and left empty is removed."""
        try:
            if not any(self.exists(r) for r in self.files) and not self._pattern_files():
                if not self._had_manifest and (self.path / MANIFEST_NAME).exists():
                    (self.path / MANIFEST_NAME).unlink()
        finally:
            self._unlock()
            self._remove_created()

    # -- manifest --------------------------------------------------------------
    def _load(self) -> None:
        m = self.path / MANIFEST_NAME
        if not m.exists():
            return
        from ..store.userfiles import parse_json, read_text

        try:
            doc = parse_json(read_text(m, "manifest"), f"manifest {str(m)!r}")
        except InvalidParameterError:
            doc = None
        if not isinstance(doc, dict) or doc.get("tool") != "quadbench":
            raise InvalidParameterError(
                f"{self.flag} {quote(str(self.path))}: {MANIFEST_NAME} is damaged or not "
                "quadbench's; move it away to let quadbench write here")
        files, dirs = doc.get("files", []), doc.get("dirs", [])
        if not isinstance(files, list) or not isinstance(dirs, list):
            raise InvalidParameterError(
                f"{self.flag} {quote(str(self.path))}: {MANIFEST_NAME} is damaged or not "
                "quadbench's; move it away to let quadbench write here")
        if doc.get("command") != self.command:
            raise InvalidParameterError(
                f"{self.flag} {quote(str(self.path))} holds the output of quadbench "
                f"{quote(doc.get('command'))}; choose another {self.flag} for {self.command}")
        # anyone can edit the manifest: an entry counts as ours only if it passes the checks
        self.files = {x for x in files if self._trusted(x, "file")}
        self.dirs = {x for x in dirs if self._trusted(x, "dir")}
        self.complete = bool(doc.get("complete", False))
        self._had_manifest = True
        if len(self.files) != len(files) or len(self.dirs) != len(dirs):
            self.save()  # the untrusted entries are dropped, never deleted

    def _trusted(self, rel: Any, kind: str) -> bool:
        """Whether ``rel``, read from the manifest, may name one of our files (or folders).

        It must be a canonical relative path (no ``..``, ``.``, empty part or absolute
        path), one this command writes (:data:`OUTPUTS`), whose resolved parent lies inside
        the folder's real path, and what is there now must be missing or a regular file
        (``kind="file"``) or a folder (``kind="dir"``), never a symbolic link.
        """
        if not isinstance(rel, str) or not rel or "\x00" in rel or "\\" in rel:
            return False
        pure = PurePosixPath(rel)
        if pure.is_absolute() or pure.as_posix() != rel or ".." in pure.parts \
                or rel in (LOCK_NAME, MANIFEST_NAME):
            return False
        if self._outputs is not None and not any(fnmatch.fnmatchcase(rel, pat)
                                                 for pat in self._outputs):
            return False
        return self._inside(rel, kind)

    def _inside(self, rel: str, kind: str) -> bool:
        """Whether ``rel`` resolves inside the folder to a missing entry or one of ``kind``."""
        root = os.path.realpath(self.path)
        head, name = os.path.split(rel)
        parent = os.path.realpath(os.path.join(root, head))
        if parent != root and not parent.startswith(root.rstrip(os.sep) + os.sep):
            return False  # a symbolic link on the way leads out of the folder
        try:
            mode = os.lstat(os.path.join(parent, name)).st_mode
        except FileNotFoundError:
            return True  # nothing there: nothing to delete, and ours once written
        except (OSError, ValueError):
            return False
        return stat.S_ISDIR(mode) if kind == "dir" else stat.S_ISREG(mode)

    @property
    def had_manifest(self) -> bool:
        """Whether the folder already held this command's manifest when it was opened."""
        return self._had_manifest

    def save(self) -> None:
        """Write the manifest (atomically)."""
        doc = {"tool": "quadbench", "format": 1, "command": self.command,
               "complete": self.complete, "files": sorted(self.files),
               "dirs": sorted(self.dirs), "patterns": list(self.patterns)}
        atomic_write_text(self.path / MANIFEST_NAME, json.dumps(doc, indent=1))

    def exists(self, rel: str) -> bool:
        """Whether ``rel`` (relative to the folder) exists (a link counts)."""
        p = self.path / rel
        return p.exists() or p.is_symlink()

    def owns(self, rel: str) -> bool:
        """Whether ``rel`` is one of this command's outputs (listed or matching a pattern).

        What is there must also be what quadbench writes: a regular file (a folder for a
        listed folder) inside the folder, or nothing; a link or a folder at a file's name is
        not ours.
        """
        if rel in (LOCK_NAME, MANIFEST_NAME):
            return True
        if rel in self.dirs:
            return self._inside(rel, "dir")
        if rel in self.files or any(fnmatch.fnmatchcase(rel, pat) for pat in self.patterns):
            return self._inside(rel, "file")
        return False

    def _pattern_files(self) -> list[str]:
        if not self.patterns:
            return []
        # regular files only: a link or a folder with a chunk's name is not ours
        return sorted(e.name for e in os.scandir(self.path)
                      if any(fnmatch.fnmatchcase(e.name, pat) for pat in self.patterns)
                      and e.is_file(follow_symlinks=False))

    def refuse_foreign(self, rels: Iterable[str]) -> None:
        """Refuse (exit 2) when any of ``rels`` exists and is not ours."""
        for rel in rels:
            if self.exists(rel) and not self.owns(rel):
                raise InvalidParameterError(
                    f"{self.flag} {quote(str(self.path))} holds {rel}, which quadbench did not "
                    f"write; move it away or choose another {self.flag} (quadbench never "
                    "overwrites files it did not write)")

    def claim(self, rels: Iterable[str], dirs: Iterable[str] = ()) -> None:
        """Record ``rels`` (files) and ``dirs`` as ours before writing them."""
        # names matching a pattern are ours by name: not listed (a sweep writes thousands)
        new_f = {r for r in rels if not any(fnmatch.fnmatchcase(r, p) for p in self.patterns)}
        new_f -= self.files
        new_d = set(dirs) - self.dirs
        for rel in new_f:  # the folders a file needs are ours too when we create them
            parent = Path(rel).parent
            while str(parent) != ".":
                if not self.exists(str(parent)):
                    new_d.add(parent.as_posix())
                parent = parent.parent
        if new_f or new_d:
            self.files |= new_f
            self.dirs |= new_d
            self.save()

    def adopt(self, rels: Iterable[str]) -> None:
        """Record files an earlier quadbench version wrote (verified by the caller)."""
        self.claim(rels)

    def write_bytes(self, rel: str, data: bytes) -> Path:
        """Write ``rel`` atomically, after checking it is not a foreign file."""
        from ..store.atomic import atomic_write_bytes

        self.refuse_foreign([rel])
        self.claim([rel])
        target = self.path / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(target, data)
        return target

    def owned_files(self) -> list[str]:
        """Our files that exist now (listed ones and pattern matches)."""
        listed = [r for r in self.files if self.exists(r)]
        return sorted(set(listed) | set(self._pattern_files()))

    def remove(self, rel: str) -> None:
        """Delete one of our files (a foreign one is refused).

        Only a regular file inside the folder is deleted; a listed name where something
        else is now (a link, a folder) is dropped from the listing and left as it is.
        """
        if rel not in self.files and not any(fnmatch.fnmatchcase(rel, pat)
                                             for pat in self.patterns):
            raise InvalidParameterError(f"refusing to remove {rel!r}: quadbench did not "
                                        "write it")
        if self._inside(rel, "file") and self.exists(rel):  # checked again right before
            (self.path / rel).unlink()
        self.files.discard(rel)

    def remove_owned(self, keep: Iterable[str] = ()) -> None:
        """``--force``: delete every file this command wrote here, and its empty folders.

        Foreign files are untouched, also inside folders we created (such a folder stays).
        """
        kept = set(keep)
        for rel in self.owned_files():
            if rel not in kept:
                self.remove(rel)
        for rel in sorted(self.dirs, key=lambda r: -r.count("/")):
            p = self.path / rel
            if self._inside(rel, "dir") and p.is_dir() and not p.is_symlink():
                if rel.startswith("_"):  # our own scratch folders hold only our files
                    shutil.rmtree(p, ignore_errors=True)
                else:
                    try:
                        p.rmdir()
                    except OSError:
                        continue  # it holds foreign files: keep it (and its listing)
            self.dirs.discard(rel)
        self.complete = False
        self.save()

    def scratch(self, name: str) -> Path:
        """Return an empty scratch folder ``_name`` inside the folder (ours, claimed)."""
        rel = f"_{name}"
        self.refuse_foreign([rel])
        self.claim((), dirs=[rel])
        p = self.path / rel
        if p.exists() and self._inside(rel, "dir"):
            shutil.rmtree(p)
        p.mkdir()
        return p

    def publish(self, staged: Path, last: str) -> list[str]:
        """Move every file of the scratch folder ``staged`` into place; ``last`` goes last.

        Each move is an atomic rename within one file system, and the completion marker
        ``last`` is removed first and moved last, so at every moment the folder either
        holds a complete output (marker present) or visibly none. Our older files that
        the new output does not contain are removed; foreign files are never touched (a
        collision with one is refused before anything moves). Returns the files written.
        """
        new = sorted(p.relative_to(staged).as_posix() for p in staged.rglob("*")
                     if p.is_file())
        self.refuse_foreign(new)
        for rel in new:  # a foreign folder in the way of one of our files
            parent = Path(rel).parent
            while str(parent) != ".":
                q = self.path / parent
                if q.exists() and not q.is_dir():
                    self.refuse_foreign([parent.as_posix()])
                parent = parent.parent
        old = [r for r in self.owned_files() if r not in new and not r.startswith("_")]
        self.complete = False
        self.claim(new)
        if self.exists(last):
            (self.path / last).unlink()
        try:
            for rel in [r for r in new if r != last] + ([last] if last in new else []):
                target = self.path / rel
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(staged / rel, target)
        except OSError as exc:
            raise OutputError(f"cannot move the output into {str(self.path)!r}: "
                              f"{exc.strerror}") from None
        for rel in old:
            self.remove(rel)
        self.complete = True
        self.save()
        return new


_LOCK_FDS: set[int] = set()
"""The lock descriptors of the folders this process holds."""


def _drop_locks_in_child() -> None:
    # a forked child (a figure worker) shares the open lock file with its parent, and an
    # flock lasts while any descriptor of that file is open: the child closes its copies,
    # or it would keep the folder locked after a kill -9 of the parent (its OutputDir
    # objects see the other PID and leave the lock alone)
    for fd in _LOCK_FDS:
        try:
            os.close(fd)
        except OSError:
            pass
    _LOCK_FDS.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_drop_locks_in_child)


def _read_holder(fd: int) -> str:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        info: Any = json.loads(os.read(fd, 4096) or b"{}")
    except (OSError, ValueError):
        info = {}
    if not isinstance(info, dict) or "pid" not in info:
        return "pid unknown"
    return (f"pid {info.get('pid')} on {info.get('host', '?')}, quadbench "
            f"{info.get('command', '?')} since {info.get('since', '?')}")
