"""Unpack an FMU safely and read its model description once.

An FMU is a zip archive from someone else: members with absolute paths, `..` components or
symbolic links are refused before anything is written, and the binary for this platform must be
there. Each FMU file is unpacked once per process (keyed by path, size and modification time).
"""

from __future__ import annotations

import atexit
import fcntl
import os
import shutil
import stat
import tempfile
import zipfile
import zlib
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path, PurePosixPath

from fmpy.model_description import ModelDescription

from orchestrator.errors import InputError, reading
from orchestrator.paths import why_missing
from orchestrator.folders import process_alive
from orchestrator.fmu.binaries import platform_folder, shared_library_suffix
from orchestrator.fmu.description import co_simulation_identifier, read_description

_ENCRYPTED = 0x1  # general-purpose bit 0 of a zip member: encrypted


def _check_member(fmu: Path, info: zipfile.ZipInfo) -> None:
    name = info.filename
    path = PurePosixPath(name.replace("\\", "/"))
    if path.is_absolute() or name.startswith(("/", "\\")) or (len(name) > 1 and name[1] == ":"):
        raise InputError(f"{fmu}: archive member '{name}' has an absolute path; refusing to unpack")
    if ".." in path.parts:
        raise InputError(f"{fmu}: archive member '{name}' leaves the archive ('..'); refusing to unpack")
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        raise InputError(f"{fmu}: archive member '{name}' is a symbolic link; refusing to unpack")
    if info.flag_bits & _ENCRYPTED:
        raise InputError(f"{fmu}: archive member '{name}' is encrypted; cosim unpacks only archives "
                         "without a password")


def refuse_unless_regular_file(path: Path, what: str, missing_hint: str = "") -> None:
    """InputError unless `path` is a regular file (or a link to one): a folder, a named pipe or a
    device is named as such. `what` is 'FMU file' or 'SSP file'; `missing_hint` follows 'not found'."""
    if not path.exists():
        reason = why_missing(path)
        raise InputError(f"{path}: {what} not found{missing_hint}" if reason == "not found" else
                         f"{path}: {reason}, not an {what}")
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not an {what} (a zip archive)")
    if not path.is_file():
        raise InputError(f"{path}: not a regular file (a device or a named pipe), not an {what}")


def max_unpacked_bytes() -> int:
    """The most an FMU or SSP may unpack to, bytes: COSIM_MAX_UNPACKED_BYTES, default 4 GiB (zipfile
    writes no more of a member than its declared size, so the declared sum bounds the disk used)."""
    value = os.environ.get("COSIM_MAX_UNPACKED_BYTES", "")
    try:
        return int(float(value)) if value else DEFAULT_MAX_UNPACKED_BYTES
    except ValueError:
        raise InputError(f"COSIM_MAX_UNPACKED_BYTES={value!r}: expected a number of bytes") from None


def safe_extract(fmu: Path, destination: Path, skip: tuple[str, ...] = ()) -> None:
    """Unpack `fmu` into `destination` after checking every member and the unpacked size; members
    whose names start with one of `skip` are checked but not written."""
    try:
        with reading(str(fmu)), zipfile.ZipFile(fmu) as zf:
            members = zf.infolist()
            for info in members:
                _check_member(fmu, info)
            size, limit = sum(info.file_size for info in members), max_unpacked_bytes()
            if size > limit:
                raise InputError(f"{fmu}: unpacks to {size / 2**30:.3g} GiB, more than the {limit / 2**30:.3g} GiB "
                                 "allowed (set COSIM_MAX_UNPACKED_BYTES to allow more); refusing to unpack")
            zf.extractall(destination, [info for info in members if not info.filename.startswith(skip)])
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, NotImplementedError, zlib.error) as e:
        raise InputError(f"{fmu}: not an FMU (not a valid zip archive) ({e})") from None
    except OSError as e:
        raise InputError(f"{fmu}: cannot unpack ({e.strerror or e})") from None


@dataclass
class UnpackedFmu:
    """One FMU file, unpacked, with its model description and value references by name."""

    path: Path
    directory: Path

    @cached_property
    def description(self) -> ModelDescription:
        return read_description(self.directory, self.path)

    @cached_property
    def variables(self) -> dict:
        return {v.name: v for v in self.description.modelVariables}

    @cached_property
    def model_identifier(self) -> str:
        """The CoSimulation modelIdentifier, a C identifier (checked before fmpy reads the description)."""
        return co_simulation_identifier(self.directory, self.path)

    @property
    def library(self) -> Path:
        return self.directory / "binaries" / platform_folder() / (self.model_identifier + shared_library_suffix())

    def check_platform(self) -> None:
        """InputError unless the binary for this platform is a file inside the unpacked FMU (not a link
        out of it): what is loaded from an FMU comes from the FMU."""
        inside = self.directory.resolve()
        if self.library.is_file() and not self.library.resolve().is_relative_to(inside):
            raise InputError(f"{self.path}: its binary {self.library.relative_to(self.directory)} resolves to "
                             f"{self.library.resolve()}, outside the FMU; expected a file inside it")
        if not self.library.is_file():
            binaries = self.directory / "binaries"
            found = sorted(p.name for p in binaries.iterdir()) if binaries.is_dir() else []
            raise InputError(
                f"{self.path}: no binary for this platform ({platform_folder()}/"
                f"{self.library.name}); the FMU has binaries for: {', '.join(found) or 'none'}"
            )

    def output_dependencies(self) -> dict[str, list[str]]:
        """Output name -> names of the inputs it depends on directly (its direct feedthrough). FMI 2.0:
        no `dependencies` attribute means every known, so every input; a dependency on a state or
        another non-input is not feedthrough."""
        inputs = [v.name for v in self.description.modelVariables if v.causality == "input"]
        result = {}
        for unknown in self.description.outputs:
            deps = unknown.dependencies
            result[unknown.variable.name] = list(inputs) if deps is None else \
                [d.name for d in deps if d.causality == "input"]
        return result


DEFAULT_MAX_UNPACKED_BYTES = 4 * 2**30
TEMP_PREFIX = "cosim-"

OWNER_LOCK_SUFFIX = ".lock"
NOT_RUN = ("sources/", "documentation/")  # members of an FMU that running it does not read

_extracted: dict[tuple[str, int, int, tuple[str, ...]], Path] = {}
_unpacked: dict[Path, "UnpackedFmu"] = {}
_owner_locks: dict[Path, int] = {}  # folder -> its lock, open while the folder lives


def extract_once(archive: Path, prefix: str, skip: tuple[str, ...] = ()) -> Path:
    """`archive` (an FMU or SSP) extracted safely into a temporary folder, once per process per file
    version (path, size, modification time) and `skip` (see `safe_extract`); the folders are removed
    at exit."""
    status = archive.stat()
    key = (str(archive), status.st_size, status.st_mtime_ns, skip)
    if key not in _extracted:
        if not _extracted:
            remove_orphans()
        directory = _owned_folder(prefix)
        try:
            safe_extract(archive, directory, skip)
        except BaseException:
            _remove_owned(directory)
            raise
        _extracted[key] = directory
    return _extracted[key]


def _owned_folder(prefix: str) -> Path:
    """A new temporary folder `cosim-PID-PREFIX...`, owned by this process through an exclusive lock
    on the file beside it (`....lock`) that the process holds while it lives (its forked children
    share it); the kernel lets go of it when the owner dies, however it dies."""
    fd, lock = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{os.getpid()}-{prefix}", suffix=OWNER_LOCK_SUFFIX)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    directory = Path(lock[: -len(OWNER_LOCK_SUFFIX)])
    _owner_locks[directory] = fd
    directory.mkdir()
    return directory


def _remove_owned(directory: Path) -> None:
    """Remove one of this process's folders and its lock."""
    shutil.rmtree(directory, ignore_errors=True)
    directory.with_name(directory.name + OWNER_LOCK_SUFFIX).unlink(missing_ok=True)
    fd = _owner_locks.pop(directory, None)
    if fd is not None:
        os.close(fd)


def _unowned(lock: Path) -> bool:
    """Whether no process holds `lock` (its owner is gone); a lock we cannot open counts as held."""
    try:
        fd = os.open(lock, os.O_RDONLY | os.O_NOFOLLOW)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except OSError:
        return False
    finally:
        os.close(fd)


def remove_orphans() -> None:
    """Remove the unpacked FMUs and SSPs of cosim processes that are gone (killed ones): a folder
    whose owner lock no process holds. The lock, not the process id, decides, so a process in another
    PID namespace sharing this temporary folder (a container) or a reused id changes nothing; a
    folder without a lock file (an older cosim's) goes when no process has its id."""
    for folder in Path(tempfile.gettempdir()).glob(f"{TEMP_PREFIX}*-*"):
        if folder.name.endswith(OWNER_LOCK_SUFFIX):
            if not folder.with_name(folder.name[: -len(OWNER_LOCK_SUFFIX)]).exists() and _unowned(folder):
                folder.unlink(missing_ok=True)  # a lock whose folder is gone, left by a killed process
            continue
        if folder.is_symlink() or not folder.is_dir():
            continue
        lock = folder.with_name(folder.name + OWNER_LOCK_SUFFIX)
        pid = folder.name[len(TEMP_PREFIX):].split("-", 1)[0]
        if lock.exists():
            if _unowned(lock):
                shutil.rmtree(folder, ignore_errors=True)
                lock.unlink(missing_ok=True)
        elif pid.isdigit() and int(pid) != os.getpid() and not process_alive(int(pid)):
            shutil.rmtree(folder, ignore_errors=True)


def unpack(fmu: Path) -> UnpackedFmu:
    """The unpacked FMU (unpacked once per process; the folder is removed at exit)."""
    refuse_unless_regular_file(Path(fmu), "FMU file", " (run 'cosim build' to build the project's FMUs)")
    fmu = Path(fmu).resolve()
    directory = extract_once(fmu, f"{fmu.stem}-", skip=NOT_RUN)
    if directory not in _unpacked:
        unpacked = UnpackedFmu(fmu, directory)
        unpacked.check_platform()
        _unpacked[directory] = unpacked
    return _unpacked[directory]


def _cleanup() -> None:
    for directory in _extracted.values():
        _remove_owned(directory)
    _extracted.clear()
    _unpacked.clear()


atexit.register(_cleanup)
