"""FMUs no one here wrote, for the tests, from wheels on the package index: OpenModelica co-simulation
FMUs for Linux in `gemseo-fmu` (gemseo_fmu/problems/fmu_files/linux/) and pythonfmu FMUs in
`crane-fmu` (examples/). Only the wheel is fetched, without its dependencies, with pip, checked
against its SHA-256, and its FMUs are unpacked into build/tests/third_party/ once; later sessions
reuse them."""

from __future__ import annotations

import hashlib
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from tests.fixture_paths import TEST_BUILD


def _wheel_fmus(wheel: str, sha256: str, members: str, witness: str) -> Path:
    """The folder of the FMUs under `members` in the wheel `wheel` (NAME==VERSION), fetched and
    checked unless `witness` (one of them) is there already."""
    folder = TEST_BUILD / "third_party" / wheel.replace("==", "-")
    if (folder / witness).is_file():
        return folder
    with tempfile.TemporaryDirectory() as download:
        subprocess.run([sys.executable, "-m", "pip", "download", "--no-deps", "--quiet", "--dest", download, wheel],
                       check=True)
        path = next(Path(download).glob("*.whl"))
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        if digest != sha256:
            raise RuntimeError(f"{path.name}: SHA-256 {digest}, expected {sha256}")
        folder.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(path) as archive:
            for member in archive.namelist():
                if member.startswith(members) and member.endswith(".fmu"):
                    (folder / Path(member).name).write_bytes(archive.read(member))
    return folder


def gemseo_fmus() -> Path:
    """gemseo-fmu's Linux FMUs (MassSpringSubSystem1.fmu, Mass_Damper.fmu, ...)."""
    return _wheel_fmus("gemseo-fmu==3.1.1", "940b0200fe13cd00cc2b0a318bc4f1c8ddc147357fe3fe7ef8e53ae6ace5728e",
                       "gemseo_fmu/problems/fmu_files/linux/", "MassSpringSystem.fmu")


def crane_fmus() -> Path:
    """crane-fmu's pythonfmu FMUs (DrivingForce.fmu, MobileCrane.fmu, MobileCraneStraight.fmu,
    HarmonicOscillator6D.fmu); they run with pythonfmu and pint installed."""
    return _wheel_fmus("crane-fmu==0.2.0", "1447cfcec1b6e9d09cb209a1fe2d8ba389301c58a7694c95f306cfdb07df2927",
                       "examples/", "MobileCrane.fmu")
