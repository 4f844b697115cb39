"""Build every FMU of `fmu_src/` into `fmus/NAME.fmu` with the system C compiler.

One FMU = the shared FMI layer (`fmu_src/common`) + the model's physics + the C variable table and
model description generated from its `model.yaml`. Another source folder of model folders (the
tests' fixtures) builds the same way into an output folder of its own. The FMU ships all its C sources in `sources/`
(listed in the model description) so another tool can rebuild it. A build is skipped when nothing
that goes into it changed (a hash of every input, including this generator and the compiler).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from orchestrator.config.vehicle import vehicle_file
from orchestrator.errors import BuildError, InputError, did_you_mean
from orchestrator.fmu import codegen, model_table
from orchestrator.fmu.model_table import ModelTable, load_table
from orchestrator.fmu.binaries import find_compiler, platform_folder, shared_library_suffix
from orchestrator.paths import fmu_out_dir, fmu_src_dir, project_root

CFLAGS = ["-O2", "-Wall", "-Wextra", "-Werror", "-fvisibility=hidden", "-fPIC", "-shared", "-static-libgcc"]
COMMON_DIR_NAME = "common"


@dataclass
class BuildResult:
    name: str
    path: Path
    rebuilt: bool


def model_folders(src: Path | None = None) -> list[Path]:
    src = src or fmu_src_dir()
    return sorted(p for p in src.iterdir() if p.is_dir() and (p / "model.yaml").is_file())


def _common_files() -> list[Path]:
    common = fmu_src_dir() / COMMON_DIR_NAME
    return sorted(common.glob("*.[ch]")) + sorted((common / "fmi2").glob("*.h"))


def _model_files(table: ModelTable) -> list[Path]:
    headers = sorted(table.folder.glob("*.h"))
    return [table.folder / s for s in table.sources] + headers


def _resource_files(folder: Path) -> list[Path]:
    resources = folder / "resources"
    return sorted(p for p in resources.rglob("*") if p.is_file()) if resources.is_dir() else []


def _input_hash(table: ModelTable, files: list[Path], compiler: str, generated: list[Path]) -> str:
    digest = hashlib.sha256()
    generator_sources = [Path(codegen.__file__), Path(model_table.__file__), Path(__file__)]
    for path in [*table.table_files, vehicle_file(), *files, *generator_sources,
                 *_resource_files(table.folder), *generated]:
        digest.update(str(path.name).encode())
        digest.update(path.read_bytes())
    digest.update(" ".join(CFLAGS).encode())
    version = subprocess.run([compiler, "--version"], capture_output=True, text=True).stdout
    digest.update(version.encode())
    return digest.hexdigest()


def _compile(compiler: str, sources_dir: Path, c_files: list[str], output: Path) -> None:
    command = [compiler, *CFLAGS, f"-I{sources_dir}", "-o", str(output),
               *[str(sources_dir / f) for f in c_files], "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"compiling {output.stem} failed ({' '.join(command)}):\n{result.stderr.strip()}")


def _write_fmu(fmu_path: Path, table: ModelTable, xml: str, sources_dir: Path, library: Path,
               generated: list[Path]) -> None:
    """Zip the FMU next to its final place, then move it there (never a half-written FMU)."""
    fmu_path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{table.name}.", suffix=".fmu.tmp", dir=fmu_path.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("modelDescription.xml", xml)
            zf.write(library, f"binaries/{platform_folder()}/{table.name}{shared_library_suffix()}")
            for source in sorted(sources_dir.iterdir()):
                zf.write(source, f"sources/{source.name}")
            resources = table.folder / "resources"
            for path in _resource_files(table.folder):
                zf.write(path, f"resources/{path.relative_to(resources).as_posix()}")
            for path in generated:
                zf.write(path, f"resources/{path.name}")
        os.replace(tmp, fmu_path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def build_model(folder: Path, out_dir: Path, compiler: str, force: bool = False,
                work_dir: Path | None = None, generated: list[Path] | None = None) -> BuildResult:
    """Build one model folder into `out_dir/NAME.fmu` unless it is up to date; the generated
    sources and the input hash stay in `work_dir/NAME` (default: the project's `build/`).
    `generated`: files made for this FMU by another step of the build, shipped in its resources/."""
    generated = list(generated or [])
    table = load_table(folder)
    common = _common_files()
    files = common + _model_files(table)
    fmu_path = out_dir / f"{table.name}.fmu"
    work = (work_dir or project_root() / "build") / table.name
    stamp = work / "inputs.sha256"
    input_hash = _input_hash(table, files, compiler, generated)
    if not force and fmu_path.is_file() and stamp.is_file() and stamp.read_text() == input_hash:
        return BuildResult(table.name, fmu_path, rebuilt=False)

    if work.exists():
        shutil.rmtree(work)
    sources_dir = work / "sources"
    sources_dir.mkdir(parents=True)
    names = [f.name for f in files]
    duplicates = {n for n in names if names.count(n) > 1}
    if duplicates:
        raise InputError(f"{folder}: source names clash with fmu_src/common: {', '.join(sorted(duplicates))}")
    for f in files:
        shutil.copy2(f, sources_dir / f.name)
    (sources_dir / "model_vars.h").write_text(codegen.model_vars_header(table))
    (sources_dir / "model_vars.c").write_text(codegen.model_vars_source(table))
    c_files = [*(f.name for f in common if f.suffix == ".c"), "model_vars.c", *table.sources]
    xml = codegen.model_description_xml(table, c_files)
    (work / "modelDescription.xml").write_text(xml)
    library = work / f"{table.name}{shared_library_suffix()}"
    _compile(compiler, sources_dir, c_files, library)
    _write_fmu(fmu_path, table, xml, sources_dir, library, generated)
    stamp.write_text(input_hash)
    return BuildResult(table.name, fmu_path, rebuilt=True)


PYTHON_MODELS_DIR = "python"


def python_model_folders(src: Path | None = None) -> list[Path]:
    """Models written in Python (packaged with pythonfmu): `fmu_src/python/NAME/`."""
    root = (src or fmu_src_dir()) / PYTHON_MODELS_DIR
    return sorted(p for p in root.iterdir() if p.is_dir() and (p / "fmu.yaml").is_file()) if root.is_dir() else []


def build_all(names: list[str] | None = None, force: bool = False, out_dir: Path | None = None,
              src_dir: Path | None = None, work_dir: Path | None = None,
              exclude: tuple[str, ...] = ()) -> list[BuildResult]:
    """Build the named models (default: all but `exclude`) of `src_dir` (default `fmu_src/`, C models
    and Python models) into `out_dir` (default `fmus/`), working in `work_dir` (default `build/`)."""
    from orchestrator.fmu.python_build import build_python_model

    compiler = find_compiler()
    src = src_dir or fmu_src_dir()
    out = out_dir or fmu_out_dir()
    python_folders = {f.name: f for f in python_model_folders(src)}
    if names:
        python_names = [n for n in names if n in python_folders]
        names = [n for n in names if n not in python_folders]
        python_results = [build_python_model(python_folders[n], out, force) for n in python_names]
        if not names:
            return python_results
    else:
        python_results = [build_python_model(f, out, force) for f in python_folders.values()]
    folders = model_folders(src)
    if names:
        known = {f.name: f for f in folders}
        for name in names:
            if name not in known:
                candidates = [*known, *python_folders]
                raise InputError(f"{src}: no model named '{name}'{did_you_mean(name, candidates)}; "
                                 f"models: {', '.join(candidates)}")
        folders = [known[n] for n in names]
    folders = [f for f in folders if f.name not in exclude]
    return [build_model(folder, out, compiler, force, work_dir) for folder in folders] + python_results
