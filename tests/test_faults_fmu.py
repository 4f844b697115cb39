"""Faults of FMUs that come from someone else: a modelIdentifier that would load a library from
outside the FMU, and an FMU that crashes, exits or hangs under `cosim validate`. Each case checks
the exit code, that the message names the FMU and what is wrong, no traceback, and that nothing in
the working folder (or, for the subprocess cases, the temporary folder) was written or left."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
import yaml

from orchestrator.cli import main
from orchestrator.errors import InputError
from orchestrator.fmu.archive import UnpackedFmu
from orchestrator.fmu.binaries import find_compiler
from orchestrator.fmu.build import build_model
from orchestrator.master.isolated import call_isolated
from tests.fixture_paths import FIXTURE_FMU_SRC
from tests.test_bad_input import ISO, ROAD_FMU, Case, check, fmu_variant, run_case

ROOT = Path(__file__).resolve().parents[1]
ROAD = ROOT / "fmus" / "road.fmu"
CS = '<CoSimulation modelIdentifier="road"'


def _identifier(value: str):  # noqa: ANN202
    """The road FMU whose CoSimulation modelIdentifier is `value` (its binary stays road.so)."""
    return lambda: fmu_variant("road.fmu", lambda x: x.replace(CS, f'<CoSimulation modelIdentifier="{value}"', 1))


# ---- W1: a modelIdentifier is a C identifier naming a binary inside the FMU ------------------------

BAD_IDENTIFIERS = {
    "dotdot": "../../../../../../../../tmp/cosim-test-outside",
    "absolute": "/tmp/cosim-test-outside",
    "empty": "",
    "space": "road model",
    "leading-digit": "1road",
    "dash": "ro-ad",
    "too-long": "r" * 300,
}
IDENTIFIER_CASES = [
    run_case(f"{command}-identifier-{name}", *argv, says=["road.fmu", "<CoSimulation>", "modelIdentifier=",
                                                          value[:20], "C identifier" if name != "too-long" else "too long"],
             files=_identifier(value))
    for name, value in BAD_IDENTIFIERS.items()
    for command, argv in [("run", ROAD_FMU), ("validate", ["validate", "road.fmu"]),
                          ("export", ["export-ssp", ISO, "out.ssp", "--set", "components.road.fmu=road.fmu"])]
    if command == "run" or name in ("dotdot", "absolute", "empty")
]
IDENTIFIER_CASES += [
    run_case("run-model-exchange-path", *ROAD_FMU, says=["road.fmu", "<ModelExchange>", "../x", "C identifier"],
             files=lambda: fmu_variant("road.fmu", lambda x: x.replace(CS, f'<ModelExchange modelIdentifier="../x"/>{CS}', 1))),
    run_case("validate-model-exchange-path", "validate", "road.fmu", says=["road.fmu", "<ModelExchange>", "../x"],
             files=lambda: fmu_variant("road.fmu", lambda x: x.replace(CS, f'<ModelExchange modelIdentifier="../x"/>{CS}', 1))),
    run_case("run-identifier-missing", *ROAD_FMU, says=["road.fmu", "no modelIdentifier attribute"],
             files=lambda: fmu_variant("road.fmu", lambda x: x.replace(CS, "<CoSimulation", 1))),
    run_case("run-two-co-simulation", *ROAD_FMU, says=["road.fmu", "2 <CoSimulation> elements", "expected one"],
             files=lambda: fmu_variant("road.fmu", lambda x: x.replace(CS, f'{CS}/><CoSimulation modelIdentifier="road"', 1))),
]


@pytest.mark.parametrize("case", IDENTIFIER_CASES, ids=[c.id for c in IDENTIFIER_CASES])
def test_a_model_identifier_that_is_not_a_c_identifier_is_refused(case, fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    check(case, tmp_path, capsys, monkeypatch)


def _library(tmp_path: Path, name: str, body: str) -> Path:
    """A shared library `tmp_path/name.so` whose constructor runs the C statement `body`."""
    source = tmp_path / f"{name}.c"
    source.write_text("#include <stdio.h>\n#include <stdlib.h>\n#include <signal.h>\n#include <unistd.h>\n"
                      f"__attribute__((constructor)) static void loaded(void) {{ {body} }}\n")
    library = tmp_path / f"{name}.so"
    subprocess.run([find_compiler(), "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    return library


@pytest.mark.parametrize("command", ["run", "validate"])
def test_no_library_outside_the_fmu_is_loaded(command, fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    """A modelIdentifier that is a path to a library elsewhere: refused before it is loaded (the
    library's constructor would write a marker file)."""
    outside = tmp_path / "outside"
    outside.mkdir()
    marker = outside / "LOADED"
    library = _library(outside, "evil", f'FILE *f = fopen("{marker}", "w"); if (f) fclose(f);')
    target = str(library.with_suffix(""))
    work = tmp_path / "work"
    work.mkdir()
    for identifier in (target, "../" * 12 + target.lstrip("/")):
        argv = ROAD_FMU if command == "run" else ["validate", "road.fmu"]
        check(run_case(command, *argv, says=["road.fmu", "not a C identifier"], files=_identifier(identifier)),
              work, capsys, monkeypatch)
        assert not marker.exists(), f"{library} was loaded"


def test_a_binary_that_resolves_outside_the_fmu_is_refused(tmp_path):
    """A link out of the unpacked FMU (the unpacker refuses link members; this guards the loader's path)."""
    unpacked = tmp_path / "unpacked"
    with zipfile.ZipFile(ROAD) as zf:
        zf.extractall(unpacked)
    library = next((unpacked / "binaries").glob("*/road.so"))
    outside = tmp_path / "elsewhere.so"
    shutil.move(library, outside)
    library.symlink_to(outside)
    with pytest.raises(InputError, match=r"road.fmu: its binary binaries/.*/road.so resolves to .*elsewhere.so, outside the FMU"):
        UnpackedFmu(ROAD, unpacked).check_platform()


# ---- C039, C045: what cosim run refuses before loading, cosim validate refuses the same way ----------

def _without_linux_binary() -> dict[str, bytes]:
    import io

    buffer = io.BytesIO()
    with zipfile.ZipFile(ROAD) as zin, zipfile.ZipFile(buffer, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info.filename.replace("linux64", "win64").replace(".so", ".dll"), zin.read(info))
    return {"road.fmu": buffer.getvalue()}


REFUSED_ALIKE = {
    "truncated": lambda: {"road.fmu": ROAD.read_bytes()[: ROAD.stat().st_size // 2]},
    "win64-only": _without_linux_binary,
    "model-exchange-only": lambda: fmu_variant("road.fmu", lambda x: x.replace("<CoSimulation ", "<ModelExchange ")
                                               .replace("</CoSimulation>", "</ModelExchange>")),
    "fmi-3": lambda: fmu_variant("road.fmu", lambda x: x.replace('fmiVersion="2.0"', 'fmiVersion="3.0"')),
    "identifier-path": _identifier("../../x"),
}


@pytest.mark.parametrize("variant", REFUSED_ALIKE)
def test_validate_refuses_what_run_refuses_with_the_same_message(variant, fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    messages = []
    for argv in (["run", "road.fmu", "--out", "r"], ["validate", "road.fmu"]):
        folder = tmp_path / argv[0]
        folder.mkdir()
        message = check(Case(variant, argv, 2, ["road.fmu"], REFUSED_ALIKE[variant]), folder, capsys, monkeypatch)
        messages.append(message.replace(str(folder), "FOLDER"))
    assert messages[0] == messages[1] and messages[0].startswith("error: FOLDER/road.fmu: "), messages


# ---- W2: cosim validate survives the FMUs it validates ----------------------------------------------

def _crash_probe(tmp_path_factory, what: str) -> Path:  # noqa: ANN001
    """The crash_probe fixture built so that its set-up (at initialization) does `what` with its
    start values: 'crash' (SIGSEGV) or 'hang' (never returns)."""
    root = tmp_path_factory.mktemp(f"crash_probe_{what}")
    folder = root / "src" / "crash_probe"
    shutil.copytree(FIXTURE_FMU_SRC / "crash_probe", folder)
    table = yaml.safe_load((folder / "model.yaml").read_text())
    start = {"crash": "crash_value", "hang": "hang_value"}[what]
    value = next(v for v in table["variables"] if v["name"] == "value")["start"]
    next(v for v in table["variables"] if v["name"] == start)["start"] = value
    (folder / "model.yaml").write_text(yaml.safe_dump(table, sort_keys=False))
    return build_model(folder, root / "fmus", find_compiler(), work_dir=root / "work").path


@pytest.fixture(scope="module")
def crashing_fmu(tmp_path_factory) -> Path:  # noqa: ANN001
    return _crash_probe(tmp_path_factory, "crash")


@pytest.fixture(scope="module")
def hanging_fmu(tmp_path_factory) -> Path:  # noqa: ANN001
    return _crash_probe(tmp_path_factory, "hang")


def _road_with_constructor(tmp_path: Path, body: str) -> Path:
    """The road FMU whose binary is a library whose constructor runs the C statement `body`."""
    library = _library(tmp_path, "ctor", body)
    fmu = tmp_path / "ctor.fmu"
    with zipfile.ZipFile(ROAD) as zin, zipfile.ZipFile(fmu, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info, library.read_bytes() if info.filename.endswith("road.so") else zin.read(info))
    return fmu


def _validate(tmp_path: Path, *argv: str) -> tuple[subprocess.CompletedProcess, float]:
    """`cosim validate ARGV` in a subprocess whose temporary folder is tmp_path/tmp; it must be empty after."""
    temp = tmp_path / "tmp"
    temp.mkdir(exist_ok=True)
    env = dict(os.environ, TMPDIR=str(temp), PYTHONPATH=str(ROOT))
    started = time.monotonic()
    result = subprocess.run([sys.executable, "-m", "orchestrator", "validate", *argv], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=120)
    assert "Traceback" not in result.stdout + result.stderr, result.stderr
    assert list(temp.iterdir()) == [], "unpacked files were left"
    return result, time.monotonic() - started


def test_a_segfault_is_a_fail_line_and_the_next_fmu_is_validated(crashing_fmu, fmus, tmp_path):  # noqa: ANN001
    result, _ = _validate(tmp_path, str(crashing_fmu), str(ROAD))
    assert result.returncode == 1, result.stdout + result.stderr
    assert "FAIL crash_probe.fmu: crashed with signal SIGSEGV while" in result.stdout, result.stdout
    assert "ok   road.fmu" in result.stdout and "1 of 2 FMUs failed validation" in result.stdout


@pytest.mark.parametrize("body, says", [
    ("_exit(0);", "ended the process with exit code 0 while loading its binary"),
    ("exit(0);", "ended the process with exit code 0 while loading its binary"),
    ("abort();", "crashed with signal SIGABRT while loading its binary"),
    ("raise(SIGSEGV);", "crashed with signal SIGSEGV while loading its binary"),
], ids=["_exit-0", "exit-0", "abort", "segfault"])
def test_an_fmu_that_ends_the_process_is_a_fail_line(body, says, fmus, tmp_path):  # noqa: ANN001
    fmu = _road_with_constructor(tmp_path, body)
    result, _ = _validate(tmp_path, str(fmu), str(ROAD))
    assert result.returncode == 1, result.stdout + result.stderr
    assert f"FAIL ctor.fmu: {says}" in result.stdout and "ok   road.fmu" in result.stdout, result.stdout


def test_a_hanging_fmu_fails_after_the_timeout(hanging_fmu, fmus, tmp_path):  # noqa: ANN001
    result, seconds = _validate(tmp_path, "--timeout", "1", str(hanging_fmu), str(ROAD))
    assert result.returncode == 1, result.stdout + result.stderr
    assert "FAIL crash_probe.fmu: did not return within 1 s while" in result.stdout, result.stdout
    assert "--timeout SECONDS" in result.stdout and "ok   road.fmu" in result.stdout
    assert seconds < 15


@pytest.mark.parametrize("sent, code, said", [(signal.SIGINT, 130, "Ctrl-C"), (signal.SIGTERM, 143, "SIGTERM")])
@pytest.mark.parametrize("target", ["group", "process"])
def test_ctrl_c_stops_validate_of_a_hanging_fmu_within_a_second(sent, code, said, target, hanging_fmu, fmus, tmp_path):  # noqa: ANN001
    temp = tmp_path / "tmp"
    temp.mkdir()
    env = dict(os.environ, TMPDIR=str(temp), PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-m", "orchestrator", "validate", str(hanging_fmu), str(ROAD)],
                               cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not subprocess.run(["pgrep", "-P", str(process.pid)],
                                                              capture_output=True).stdout.strip():
        time.sleep(0.05)  # until the trial run's child exists (on a loaded machine, later than the unpacking)
    time.sleep(1.0)  # it hangs in set-up
    sent_at = time.monotonic()
    os.killpg(process.pid, sent) if target == "group" else os.kill(process.pid, sent)
    out, err = process.communicate(timeout=30)
    assert time.monotonic() - sent_at < 1.5, "validate did not stop within a second"
    assert process.returncode == code, out + err
    assert f"FAIL crash_probe.fmu: interrupted ({said}) while" in out, out
    assert "ok   road.fmu" not in out and "1 more FMU not validated" in err and "Traceback" not in err, err
    time.sleep(0.2)
    left = subprocess.run(["pgrep", "-g", str(process.pid)], capture_output=True, text=True).stdout.split()
    assert left == [], f"processes of validate left: {left}"
    assert list(temp.iterdir()) == [], "unpacked files were left"


def test_the_isolated_call_says_how_its_child_ended():
    """`call_isolated` itself: a value, an exit, a signal, a hang, an interruption, an exception."""
    def report_then(action):  # noqa: ANN001, ANN202
        def function(say):  # noqa: ANN001, ANN202
            say("doing it")
            return action()
        return function

    assert call_isolated(report_then(lambda: ["fine"]), 5).value == ["fine"]
    exited = call_isolated(report_then(lambda: os._exit(3)), 5)
    assert (exited.ended, exited.phase) == ("ended the process with exit code 3", "doing it")
    assert call_isolated(report_then(lambda: os.kill(os.getpid(), signal.SIGSEGV)), 5).ended == \
        "crashed with signal SIGSEGV"
    assert call_isolated(report_then(lambda: time.sleep(60)), 0.5).ended == "did not return within 0.5 s"
    assert call_isolated(report_then(lambda: time.sleep(60)), 30, interrupted=lambda: True).ended == "interrupted"
    with pytest.raises(InputError, match="bad"):
        call_isolated(report_then(lambda: (_ for _ in ()).throw(InputError("bad"))), 5)


def test_validate_timeout_must_be_a_positive_number(fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    for value in ("0", "-1", "nan", "inf"):
        check(Case(f"timeout-{value}", ["validate", "--timeout", value, str(ROAD)], 2, ["--timeout", "seconds > 0"]),
              tmp_path, capsys, monkeypatch)


def test_validate_still_passes_a_good_fmu_quickly(fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    monkeypatch.chdir(tmp_path)
    assert main(["validate", str(ROAD)]) == 0
    assert "ok   road.fmu" in capsys.readouterr().out
