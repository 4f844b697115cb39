"""What makes a result reproducible later: versions, git revision, host."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from pathlib import Path

from orchestrator import __version__
from orchestrator.paths import project_root


def _package_version(name: str) -> str | None:
    from importlib import metadata  # at the end of a run only: not on the start-up path

    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def git_revision() -> dict[str, object]:
    """The checkout's commit and whether it had uncommitted changes (None outside a checkout)."""
    root = project_root()
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        if commit.returncode != 0:
            return {"commit": None, "dirty": None}
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                                capture_output=True, text=True, timeout=10)
        return {"commit": commit.stdout.strip(), "dirty": bool(status.stdout.strip())}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}


def versions() -> dict[str, str | None]:
    found = {"forestry-cosim": __version__, "python": sys.version.split()[0]}
    for name in ("numpy", "scipy", "pandas", "pyarrow", "fmpy", "pydantic", "pyyaml"):
        found[name] = _package_version(name)
    return found


def host() -> dict[str, str]:
    return {"platform": platform.platform(), "machine": platform.machine(), "node": platform.node()}


def process_start_time() -> float | None:
    """time.time() at which this process started (from /proc on Linux, to 10 ms), or None elsewhere."""
    try:
        after_name = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        ticks = int(after_name[19])  # field 22, starttime, in clock ticks after boot
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        return time.time() - uptime + ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None
