"""This machine's FMI 2.0 binary folder, shared-library suffix and C compiler (no other imports, so
a run's start-up does not load the FMU builder)."""

from __future__ import annotations

import os
import platform
import shutil
import struct

from orchestrator.errors import InputError


def platform_folder() -> str:
    """FMI 2.0 binaries folder for this machine."""
    system = platform.system()
    bits = str(8 * struct.calcsize("P"))  # this interpreter's pointer width (platform.architecture runs `file`)
    if system == "Linux":
        return f"linux{bits}"
    if system == "Darwin":
        return "darwin64"
    return f"win{bits}"


def shared_library_suffix() -> str:
    return {"Linux": ".so", "Darwin": ".dylib"}.get(platform.system(), ".dll")


def find_compiler() -> str:
    """Path of the C compiler ($CC or gcc); InputError (exit 2) when there is none."""
    name = os.environ.get("CC", "gcc")
    path = shutil.which(name)
    if path is None:
        raise InputError(
            f"no C compiler found: '{name}' is not on PATH (install gcc, e.g. 'apt-get install gcc', "
            f"or set CC to a compiler)"
        )
    return path
