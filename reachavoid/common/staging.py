"""All-or-nothing outputs: a command's files appear together, or not at all.

A command that writes an output folder (or one output file) opens it with
:func:`output_folder` (:func:`output_file`) *before* it solves anything:

- ``--out`` is checked: it is not an existing file (folder) or folder (file),
  its parents can be created, and a lock file and a temporary folder can be
  made beside it; a failure is one :class:`~reachavoid.common.errors.SpecError` naming
  ``--out`` and the folder, and leaves nothing behind;
- the command writes into the temporary hidden folder (:attr:`Staged.dir`),
  beside ``--out`` on the same filesystem;
- when the ``with`` block ends normally the temporary folder is renamed to
  ``--out`` (for a file: its one file is renamed to ``--out``). An existing
  folder is replaced as a whole, so ``--out`` then holds exactly this run's
  files. A block that raises, an interrupt or a deadline
  (:mod:`reachavoid.common.abort`) removes the temporary folder and leaves ``--out``
  exactly as it was: not created if it was absent, its old files if it existed;
- a lock file ``.<name>.lock`` beside ``--out`` (an ``fcntl`` lock) refuses a
  second command into the same output while one runs; it is removed on exit;
- an ``OSError`` raised while writing names the final path (``<out>/<file>``),
  never a temporary one.

An existing folder is replaced only if it looks like an earlier output: it
holds no sub-folder, and it is empty or holds a JSON file of reachavoid (with
``scenario`` or ``files``). Anything else (``--out .``, a home folder) is
refused up front rather than deleted.

:func:`atomic_file` writes one file through a temporary name and a rename, for
the library's own writers (figures, saved strategies) used outside a command.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from reachavoid.common import abort
from reachavoid.common.errors import SpecError

__all__ = ["Staged", "output_folder", "output_file", "atomic_file", "atomic_write"]


def atomic_file(dest: str | os.PathLike[str], write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp)`` for a temporary file beside ``dest``, then rename it to ``dest``.

    The file gets the permissions of a plain ``open`` (0666 less the umask). An
    ``OSError`` names ``dest``, and the temporary file is removed on any error.
    """
    dest = Path(dest)
    tmp: Path | None = None
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(dir=dest.parent, prefix=f".{dest.stem}.", suffix=dest.suffix)
        os.close(fd)
        tmp = Path(name)
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, dest)
    except OSError as exc:
        _unlink(tmp)
        raise OSError(exc.errno, exc.strerror or str(exc), str(dest)) from None
    except BaseException:
        _unlink(tmp)
        raise
    return dest


def _unlink(p: Path | None) -> None:
    if p is not None:
        try:
            p.unlink()
        except OSError:
            pass


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


class Staged:
    """An output being written: :attr:`dir` is where to write, :attr:`out` where it goes.

    For a single file (:func:`output_file`) write :attr:`path`.
    """

    def __init__(self, out: Path, single: bool, flag: str = "--out") -> None:
        self.out = out  # as given (messages)
        self.single = single
        self.flag = flag
        self._abs = Path(os.path.abspath(out))  # names beside it: the lock, the temporary folder
        self._base = self._abs.parent if single else self._abs
        self._lock = _Lock(self._abs)
        self._created: list[Path] = []
        self._aside: Path | None = None
        self._committing = self._committed = self._done = False
        #: Entries :meth:`write_last` adds to its JSON (the command's ``--set`` overrides, for one).
        self.summary_extra: dict = {}
        self.dir = self._open()

    @property
    def path(self) -> Path:
        """The file to write (single-file outputs)."""
        return self.dir / self.out.name

    def names(self) -> list[str]:
        """The files written so far, relative to :attr:`dir` (and so to ``--out``), sorted."""
        return sorted(str(p.relative_to(self.dir)) for p in self.dir.rglob("*") if not p.is_dir())

    def write_last(self, name: str, data: dict) -> dict:
        """Write ``data`` as the JSON file ``name`` with ``files``: every file of the folder, itself
        included (names relative to ``--out``), and :attr:`summary_extra`; call it after the other
        files are written."""
        data.update(self.summary_extra)
        data["files"] = sorted({*self.names(), name})
        text = json.dumps(data, indent=2) + "\n"
        atomic_file(self.dir / name, lambda tmp: tmp.write_text(text))
        return data

    def final(self, p: str | os.PathLike[str]) -> Path:
        """Where a path under :attr:`dir` ends up."""
        return self._base / Path(p).relative_to(self.dir)

    # ---------------------------------------------------------------- opening

    def _refuse(self, why: str) -> SpecError:
        return SpecError(why, source=str(self.out), field=self.flag)

    def _open(self) -> Path:
        out = self._abs
        if self.single and out.is_dir():
            raise self._refuse("is a folder; give a file name")
        if not self.single and out.exists() and not out.is_dir():
            raise self._refuse("exists and is not a folder; give a folder name")
        if not self.single and out.is_dir():
            _replaceable(out, self._refuse)
        self._make_parents()
        try:
            self._lock.acquire(self._refuse)
            tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.")).absolute()
        except OSError as exc:
            self._undo_open()
            raise self._refuse(f"cannot write in the folder {out.parent}: {exc.strerror or exc}") from None
        except BaseException:
            self._undo_open()
            raise
        return tmp

    def _make_parents(self) -> None:
        missing = []
        p = self._abs.parent
        while not p.exists() and p != p.parent:
            missing.append(p)
            p = p.parent
        if not p.is_dir():
            raise self._refuse(f"{p} is not a folder")
        for q in reversed(missing):
            try:
                q.mkdir()
            except OSError as exc:
                self._undo_open()
                raise self._refuse(f"cannot create the folder {q}: {exc.strerror or exc}") from None
            self._created.append(q)

    def _undo_open(self) -> None:
        self._lock.release()
        for q in reversed(self._created):
            try:
                q.rmdir()
            except OSError:
                pass
        self._created = []

    # ---------------------------------------------------------------- closing

    def commit(self) -> None:
        """Move the written files into place (the old folder, if any, replaced as a whole)."""
        out = self._abs
        with abort.critical():
            self._committing = True
            os.chmod(self.dir, 0o777 & ~_umask())
            if self.single:
                os.replace(self.path, out)
            else:
                if out.is_dir():
                    self._aside = self.dir.with_name(self.dir.name + ".old")
                    os.rename(out, self._aside)
                os.rename(self.dir, out)
            self._committed = True
        self.cleanup()

    def cleanup(self) -> None:
        """Undo an unfinished commit, remove the temporary folders, release the lock (idempotent;
        an interrupt waits for it)."""
        with abort.critical():
            if self._done:
                return
            if self._committing and not self._committed:
                self._undo_commit()
            if self._aside is not None:
                _rmtree(self._aside)
            _rmtree(self.dir)
            if not self._committed:
                self._undo_open()
            self._lock.release()
            self._done = True

    def _undo_commit(self) -> None:
        """Put the old state back, whichever step of :meth:`commit` failed at."""
        aside, out = self._aside, self._abs
        moved = aside is not None and os.path.lexists(aside)
        if not self.single and not os.path.lexists(self.dir) and os.path.lexists(out):
            os.rename(out, self.dir)  # the new folder was in place, _committed not yet set
        if aside is not None and moved and not os.path.lexists(out):
            os.rename(aside, out)


def _rmtree(p: Path) -> None:
    if p.is_symlink():
        p.unlink()
        return
    for _ in range(5):  # a thread still writing may add a file while it is removed
        if not os.path.lexists(p):
            return
        shutil.rmtree(p, ignore_errors=True)


def _replaceable(out: Path, refuse: Callable[[str], SpecError]) -> None:
    """Refuse to replace a folder that is not an earlier output (see the module docstring)."""
    try:
        if out.resolve() in (Path.cwd().resolve(), *Path.cwd().resolve().parents):
            raise refuse("is the working folder or holds it; a run replaces its output folder as a whole")
        entries = list(out.iterdir())
    except OSError as exc:
        raise refuse(f"cannot read the folder: {exc.strerror or exc}") from None
    if not entries:
        return
    jsons = sorted((p for p in entries if p.suffix == ".json"), key=lambda p: p.name != "summary.json")
    if any(p.is_dir() for p in entries) or not any(_ours(p) for p in jsons):
        raise refuse("holds files reachavoid did not write (no output JSON, or a sub-folder); a run "
                     "replaces its output folder as a whole, so give a new or empty folder or an "
                     "earlier output folder")


def _ours(p: Path) -> bool:
    try:
        if p.stat().st_size > 2**20:  # a saved BDD, not a summary
            return False
        data = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    return isinstance(data, dict) and ("scenario" in data or "files" in data)


class _Lock:
    """An ``fcntl`` lock on ``.<name>.lock`` beside the output, removed when released."""

    def __init__(self, out: Path) -> None:
        self.path = out.with_name(f".{out.name}.lock")
        self.fd: int | None = None

    def acquire(self, refuse: Callable[[str], SpecError]) -> None:
        for _ in range(10):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                    raise refuse("another reachavoid command is writing it now; wait for it to "
                                 "finish or give another name") from None
                raise
            try:  # the holder before us may have removed the file as we opened it
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self.fd = fd
                return
            os.close(fd)
        raise refuse("its lock file keeps changing; another command is writing it")

    def release(self) -> None:
        if self.fd is None:
            return
        fd, self.fd = self.fd, None
        try:
            os.unlink(self.path)
        except OSError:
            pass
        os.close(fd)


@contextmanager
def _staged(out: str | os.PathLike[str], single: bool, flag: str) -> Iterator[Staged]:
    with abort.critical():  # an interrupt comes before the lock is taken or after it is registered
        st = Staged(Path(out), single, flag)
        token = abort.register(st.cleanup)
    try:
        try:
            yield st
            st.commit()
        except OSError as exc:
            raise _final_error(exc, st) from None
    finally:
        try:
            st.cleanup()
        finally:
            abort.unregister(token)


def _final_error(exc: OSError, st: Staged) -> OSError:
    """The same error, naming the final path of a file under the temporary folder."""
    name = exc.filename
    if name is not None:
        name = os.fsdecode(name)
        try:
            name = str(st.final(Path(name).absolute()))
        except ValueError:
            pass
    return OSError(exc.errno, exc.strerror or str(exc), name)


@contextmanager
def output_folder(out: str | os.PathLike[str], flag: str = "--out") -> Iterator[Staged]:
    """Stage an output folder (module docstring): ``with output_folder(p) as st:`` write under ``st.dir``.

    ``flag`` is the option that named it, for the messages.
    """
    with _staged(out, False, flag) as st:
        yield st


@contextmanager
def output_file(out: str | os.PathLike[str], flag: str = "--out") -> Iterator[Staged]:
    """Stage one output file (module docstring): ``with output_file(p) as st:`` write ``st.path``."""
    with _staged(out, True, flag) as st:
        yield st


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename (an error names ``path``)."""
    if isinstance(data, bytes):
        atomic_file(path, lambda tmp: tmp.write_bytes(data))
    else:
        atomic_file(path, lambda tmp: tmp.write_text(data))
