"""A result folder is written completely or not at all, and never at the cost of what was there.

Files go to a hidden staging sibling (`.NAME.staging-PID`) that is renamed into place when the run
ends. A folder cosim wrote carries a marker (`.cosim-result`) listing its files; `--force` replaces
only such a folder, and only while it holds nothing else. The staging folder doubles as the lock:
while a live process stages NAME, a second run into NAME is refused. Staging folders of processes
that no longer exist (a killed run) are removed when the next run into the same folder starts.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from orchestrator import __version__
from orchestrator.config.loader import dump_yaml
from orchestrator.errors import InputError, SimulationError
from orchestrator.folders import process_alive, refuse_unusable_folder

MARKER = ".cosim-result"


@contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """An exclusive lock on `folder` (a directory) among cosim processes, for a check-and-rename."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def written_files(path: Path) -> list[str] | None:
    """The files cosim wrote into result folder `path` (its marker), or None if it has no marker."""
    try:
        return list(json.loads((path / MARKER).read_text())["files"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def foreign_files(path: Path) -> list[str]:
    """Entries of `path` that are not regular files its marker lists (cosim writes only files, never
    folders or links, so anything else is the user's)."""
    written = set(written_files(path) or []) | {MARKER}
    return sorted(p.name for p in path.iterdir()
                  if p.name not in written or p.is_symlink() or not p.is_file())


def add_written_file(path: Path, name: str) -> None:
    """Record in result folder `path`'s marker that cosim wrote file `name` there."""
    files = written_files(path) or []
    if name not in files:
        marker = json.loads((path / MARKER).read_text())
        marker["files"] = sorted([*files, name])
        tmp = path / f".{MARKER}.tmp"
        tmp.write_text(json.dumps(marker) + "\n")
        os.replace(tmp, path / MARKER)


class ResultFolder:
    """`with ResultFolder(out) as folder: folder.write_json(...)`; on a clean exit the folder appears.

    Construction checks `out` (InputError, nothing written); entering creates the staging folder (so an
    unwritable place is found before any simulation); an exception inside removes it again."""

    def __init__(self, path: Path, overwrite: bool = False) -> None:
        self.given = Path(path)
        self.path = Path(os.path.abspath(path))
        self.overwrite = overwrite
        self.staging: Path | None = None
        self.published: Path | None = None
        self.created: Path | None = None  # the outermost parent folder __enter__ had to make
        cwd = Path.cwd().resolve()
        if self.path.exists() and (self.path.resolve() == cwd or self.path.resolve() in cwd.parents):
            raise InputError(f"--out {self.given}: is the working folder or holds it; choose a folder of its own")
        self._check_target()

    def _check_target(self) -> None:
        path, given = self.path, self.given
        refuse_unusable_folder(Path(given), "--out")
        if not path.is_dir() or not any(path.iterdir()):
            return
        if written_files(path) is None:
            raise InputError(f"--out {given}: folder exists, is not empty and is not a result folder of cosim "
                             "(no .cosim-result marker); choose another folder (--force replaces only a "
                             "folder cosim wrote)")
        if not self.overwrite:
            raise InputError(f"--out {given}: a result folder exists there (choose another or pass --force)")
        foreign = foreign_files(path)
        if foreign:
            raise InputError(f"--out {given}: holds files cosim did not write ({', '.join(foreign[:5])}); "
                             "--force replaces only a result folder as cosim wrote it")

    def _stagings(self) -> list[tuple[Path, int]]:
        prefix = f".{self.path.name}.staging-"
        found = []
        for entry in self.path.parent.glob(prefix + "*"):
            try:
                found.append((entry, int(entry.name[len(prefix):])))
            except ValueError:
                continue
        return found

    def __enter__(self) -> "ResultFolder":
        parent = self.path.parent
        self.created = next((a for a in reversed([parent, *parent.parents]) if not a.exists()), None)
        try:
            parent.mkdir(parents=True, exist_ok=True)
            with _locked(parent):
                for staging, pid in self._stagings():
                    if pid != os.getpid() and process_alive(pid):
                        raise InputError(f"--out {self.given}: another cosim run (process {pid}) is writing "
                                         "this folder; wait for it or choose another folder")
                    shutil.rmtree(staging, ignore_errors=True)  # left by a run that was killed
                self.staging = parent / f".{self.path.name}.staging-{os.getpid()}"
                self.staging.mkdir()
        except OSError as e:
            self._remove_created()
            raise InputError(f"--out {self.given}: cannot write there ({e.filename}: {e.strerror})") from None
        except InputError:
            self._remove_created()
            raise
        return self

    def _remove_created(self) -> None:
        """Remove the (empty) parent folders __enter__ made, so a refused run leaves nothing behind."""
        if self.created is None:
            return
        folder = self.path.parent
        while True:
            try:
                folder.rmdir()
            except OSError:
                return
            if folder == self.created:
                return
            folder = folder.parent

    def require_space(self, needed: int) -> None:
        """InputError when the folder's file system has fewer than `needed` bytes free (an upper
        bound of what the run will write), so a full disk is found before the simulation."""
        assert self.staging is not None
        free = shutil.disk_usage(self.staging).free
        if free < needed:
            shutil.rmtree(self.staging, ignore_errors=True)
            self._remove_created()
            raise InputError(f"--out {self.given}: {free / 2**20:.0f} MiB free there, and the run may write up to "
                             f"{needed / 2**20:.0f} MiB; free some space or choose another place")

    def file(self, name: str) -> Path:
        assert self.staging is not None
        return self.staging / name

    def write_json(self, name: str, data: Any) -> None:
        self.file(name).write_text(json.dumps(data, indent=2, sort_keys=False, default=str) + "\n")

    def write_yaml(self, name: str, data: Any) -> None:
        self.file(name).write_text(dump_yaml(data))

    def __exit__(self, exc_type, exc, tb) -> None:  # noqa: ANN001
        assert self.staging is not None
        if exc_type is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self._remove_created()
            if issubclass(exc_type, OSError):  # a full disk, a folder made read-only meanwhile
                raise SimulationError(f"--out {self.given}: the results could not be written "
                                      f"({exc.strerror or exc}); nothing was changed there") from None
            return
        try:
            files = sorted(p.name for p in self.staging.iterdir())
            (self.staging / MARKER).write_text(json.dumps({"written_by": f"cosim {__version__}", "files": files}) + "\n")
            with _locked(self.path.parent):
                self.published = self._publish()
        except OSError as e:
            shutil.rmtree(self.staging, ignore_errors=True)
            raise SimulationError(f"--out {self.given}: the results could not be written ({e.strerror}); "
                                  "nothing was changed there") from None

    def _publish(self) -> Path:
        """Rename the staging folder into place, unless what is there now may not be replaced: then
        under a free sibling name (NAME-2, NAME-3, ...), which is returned."""
        assert self.staging is not None
        path = self.path
        if not path.exists() or (path.is_dir() and not any(path.iterdir())):
            os.replace(self.staging, path)
            return path
        if path.is_dir() and self.overwrite and written_files(path) is not None and not foreign_files(path):
            old = path.with_name(f".{path.name}.old-{os.getpid()}")
            os.replace(path, old)
            os.replace(self.staging, path)
            shutil.rmtree(old, ignore_errors=True)
            return path
        n = 2
        while path.with_name(f"{path.name}-{n}").exists():
            n += 1
        aside = path.with_name(f"{path.name}-{n}")
        os.replace(self.staging, aside)
        return aside

    @property
    def moved(self) -> bool:
        """True when the results had to go to a sibling folder (something else took `path` meanwhile)."""
        return self.published is not None and self.published != self.path
