"""All-or-nothing output: files are written under temporary names and renamed together.

A command that writes several files stages each one with
:meth:`OutputSet.stage`, writes to the temporary path it returns, and calls
:meth:`OutputSet.commit` when everything succeeded. On any error the
temporary files are removed and the previous outputs, if any, are untouched.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from usvplan.errors import OutputError


def _default_mode() -> int:
    """Permissions a newly created file gets under the current umask (mkstemp uses 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


class OutputSet:
    """A group of output files committed together.

    Parameters
    ----------
    overwrite
        Allow replacing existing files; without it an existing output is an
        error before anything is computed.
    """

    def __init__(self, overwrite: bool = False, create_dirs: bool = False) -> None:
        self.overwrite = overwrite
        self.create_dirs = create_dirs
        self._staged: list[tuple[Path, Path]] = []
        self._stale: list[Path] = []
        self._writable: set[Path] = set()

    def _existing_folder(self, path: Path) -> Path:
        """The folder to stage in: the output's own, or (creating folders) its nearest existing ancestor."""
        parent = path.parent if str(path.parent) else Path(".")
        if parent.is_dir():
            return parent
        if parent.exists():
            raise OutputError(f"{path}: {parent} is not a folder")
        if not self.create_dirs:
            raise OutputError(f"{path}: folder {parent} does not exist")
        for up in parent.parents:
            if up.exists():
                if not up.is_dir():
                    raise OutputError(f"{path}: {up} is not a folder")
                return up
        return Path(".")

    def check(self, final: str | os.PathLike[str]) -> Path:
        """Validate an output path now, before the work: its folder exists, it may be written."""
        path = Path(final)
        folder = self._existing_folder(path)
        if path.is_dir():
            raise OutputError(f"{path}: is a directory")
        if path.exists() and not self.overwrite:
            raise OutputError(f"{path}: exists; use --overwrite to replace it")
        if folder not in self._writable:
            # os.access says yes to root on any folder: only writing a file there tells.
            try:
                with tempfile.TemporaryFile(dir=folder):
                    pass
            except OSError as exc:
                raise OutputError(f"{path}: folder {folder} is not writable ({exc.strerror or exc})") from None
            self._writable.add(folder)
        return path

    def stage(self, final: str | os.PathLike[str]) -> Path:
        """A temporary path, beside ``final`` (or in its nearest existing folder), to write to."""
        path = self.check(final)
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=self._existing_folder(path))
        except OSError as exc:
            raise OutputError(f"{path}: cannot write there ({exc.strerror or exc})") from None
        os.close(fd)
        self._staged.append((Path(tmp), path))
        return Path(tmp)

    def remove_on_commit(self, paths: list[Path]) -> None:
        """Old outputs to delete when the new ones are committed (checked as outputs: ``--overwrite`` given)."""
        self._stale.extend(self.check(p) for p in paths)

    def commit(self) -> list[Path]:
        """Rename every staged file to its final name, delete the stale ones; return the final paths."""
        for old in self._stale:
            old.unlink(missing_ok=True)
        self._stale.clear()
        done = []
        mode = _default_mode()
        for tmp, final in self._staged:
            os.chmod(tmp, mode)
            final.parent.mkdir(parents=True, exist_ok=True)
            os.replace(tmp, final)
            done.append(final)
        self._staged.clear()
        return done

    def abort(self) -> None:
        """Remove every staged file (and side files GDAL may have left beside it)."""
        for tmp, _ in self._staged:
            for p in (tmp, Path(str(tmp) + ".aux.xml")):
                try:
                    p.unlink()
                except FileNotFoundError:
                    pass
        self._staged.clear()

    @contextmanager
    def transaction(self) -> Iterator[OutputSet]:
        """Commit on success, abort on any exception."""
        try:
            yield self
        except BaseException:
            self.abort()
            raise
        self.commit()
