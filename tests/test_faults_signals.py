"""Crashes, hangs and stop signals: an FMU that does not return from a call, Ctrl-C typed at a
terminal, SIGTERM to cosim alone, a signal as a command ends, and the places results go when
something else takes them (a symbolic link at --out, stdout on a full device).

Each case runs `cosim` as a user would (a subprocess in its own session, or in-process where no
signal is needed) and asserts the exit code, a message naming the component, file or stream, that
no traceback is printed, and what is left: the result folder, and no process, staging folder or
unpacked FMU of the command.
"""

from __future__ import annotations

import json
import os
import pty
import select
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.master.isolated import STOP_GRACE_SECONDS, call_under_way
from orchestrator.master.result import FMU_CALLS, STEPPING
from orchestrator.paths import configs_dir, project_root
from orchestrator.stop_signals import command, raise_interrupted
from tests.fixture_paths import FIXTURE_CONFIGS

ISO = str(configs_dir() / "runs" / "passive_iso_f.yaml")
QUICK = ["--set", "metrics.enabled=false", "--set", "experiment.stop=0.01"]
PROBE = str(FIXTURE_CONFIGS / "xt28_crash_probe.yaml")
NO_METRICS = ["--set", "metrics.enabled=false"]
HANGS = {  # where crash_probe never returns: its set-up (value == hang_value) or fmi2DoStep from t = 0.5 s
    "set-up": ["--set", "components.probe.parameters.value=2.0"],
    "step": ["--set", "components.probe.parameters.hang_after=0.5"],
}
COSIM = [sys.executable, "-m", "orchestrator"]


def _ignoring_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def start(argv: list[str], cwd: Path, ignore_sigint: bool = False) -> subprocess.Popen:
    """`cosim ARGV` in its own session (its own process group), SIGINT at its default unless asked
    to start with it ignored (as a shell script's `&` starts a command)."""
    preexec = _ignoring_sigint if ignore_sigint else (lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    return subprocess.Popen([*COSIM, *argv], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=preexec,
                            env={**os.environ, "PYTHONPATH": str(project_root())})


def group_members(pgid: int) -> set[int]:
    listed = subprocess.run(["pgrep", "-g", str(pgid)], capture_output=True, text=True).stdout.split()
    return {int(pid) for pid in listed}


def wait_for(condition, seconds: float = 90.0) -> None:  # noqa: ANN001
    deadline = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < deadline, "the moment to signal never came"
        time.sleep(0.05)


def assert_nothing_left(pgid: int, pids: set[int], folder: Path) -> None:
    """No process of the group, no staging folder in `folder`, no unpacked FMU of `pids` (0.5 s after the exit)."""
    deadline = time.monotonic() + 2.0
    while group_members(pgid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not group_members(pgid), f"processes outlived cosim: {group_members(pgid)}"
    assert not list(folder.glob(".*staging*")), list(folder.iterdir())
    left = [p for pid in pids for p in Path(tempfile.gettempdir()).glob(f"cosim-{pid}-*")]
    assert not left, left


# ---- an FMU call that does not return, and a stop request -------------------------------------------

@pytest.mark.parametrize("where", sorted(HANGS))
@pytest.mark.parametrize("how", ["SIGINT to the group", "SIGTERM to cosim"])
def test_a_stop_ends_a_run_whose_fmu_does_not_return(where, how, fmus, tmp_path):
    """crash_probe sleeps forever in set-up or in fmi2DoStep: a stop request still ends the run
    within a second or so (the child gets STOP_GRACE_SECONDS, then is killed), keeps the series
    so far, names the component, its file and the call, exits 128 + signal, and leaves nothing."""
    import pandas as pd

    process = start(["run", PROBE, *NO_METRICS, *HANGS[where], "--set", "experiment.stop=100", "--out", "r"], tmp_path)
    wait_for(lambda: list(tmp_path.glob(".r.staging-*")))
    time.sleep(3.0)  # the FMUs are loaded and the probe is stuck
    pids = group_members(process.pid)
    sent = time.monotonic()
    if how == "SIGINT to the group":
        os.killpg(process.pid, signal.SIGINT)
    else:
        process.send_signal(signal.SIGTERM)
    out, err = process.communicate(timeout=30)
    lag = time.monotonic() - sent
    code = 130 if how.startswith("SIGINT") else 143
    assert process.returncode == code, err
    assert lag < STOP_GRACE_SECONDS + 2.5, lag
    assert "Traceback" not in err + out
    assert "probe (crash_probe.fmu) had not returned from its FMU call" in err, err
    call = "during set-up, in fmi2" if where == "set-up" else "in fmi2Set*/fmi2DoStep/fmi2Get* at t = 0.5 s"
    assert call in err, err
    run = json.loads((tmp_path / "r" / "run.json").read_text())
    assert run["status"] == "interrupted" and "probe (crash_probe.fmu)" in run["reason"]
    series = pd.read_parquet(tmp_path / "r" / "timeseries.parquet")
    assert len(series) == (0 if where == "set-up" else 501)
    assert_nothing_left(process.pid, pids, tmp_path)


def test_ctrl_c_stops_a_run_started_with_sigint_ignored(fmus, tmp_path):
    """A shell script's `cosim run ... &` starts cosim with SIGINT ignored; a Ctrl-C (SIGINT to the
    group) still stops it and keeps the series."""
    process = start(["run", ISO, *NO_METRICS, "--set", "experiment.stop=900", "--out", "r"], tmp_path,
                    ignore_sigint=True)
    wait_for(lambda: list(tmp_path.glob(".r.staging-*")))
    time.sleep(2.0)
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=30)
    assert process.returncode == 130, err
    assert "interrupted (Ctrl-C) at t = " in err and "Traceback" not in err
    assert json.loads((tmp_path / "r" / "run.json").read_text())["status"] == "interrupted"


# ---- a crash during set-up is named -------------------------------------------------------------------

def test_a_crash_in_set_up_names_the_component_its_file_and_the_call(fmus, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(["run", PROBE, *NO_METRICS, "--set", "components.probe.parameters.value=1.0", "--out", "crash"])
    out = capsys.readouterr().out
    assert code == 1, out
    assert "probe (crash_probe.fmu) crashed with signal SIGSEGV during set-up, in fmi2" in out, out
    run = json.loads((tmp_path / "crash" / "run.json").read_text())
    assert run["status"] == "failed" and "probe (crash_probe.fmu)" in run["reason"] and run["failure_time"] == 0.0


@pytest.mark.parametrize("call, says", [
    ("loading its shared library", "during set-up, in loading its shared library at t = 0 s"),
    ("fmi2Instantiate", "during set-up, in fmi2Instantiate at t = 0 s"),
    ("fmi2FreeInstance", "in fmi2FreeInstance after the run"),
    (FMU_CALLS[STEPPING], "in fmi2Set*/fmi2DoStep/fmi2Get* at t = 0.25 s"),
])
def test_the_crash_location_names_every_call(call, says, fmus):
    from orchestrator.study.run import prepare

    system = prepare(PROBE, []).system
    probe = [c.name for c in system.components].index("probe")
    who, what, _ = call_under_way(system, np.array([probe, 0.0 if "set-up" in says else 0.25, FMU_CALLS.index(call)]))
    assert who == "probe (crash_probe.fmu)" and what.startswith(says), what


def test_set_up_marks_each_fmu_call_and_hands_over_to_the_loop(fmus):
    """The loaded system marks its set-up calls in the crash location and says STEPPING once set up."""
    from orchestrator.master import Simulator
    from orchestrator.master.result import new_crash_location
    from orchestrator.study.run import prepare

    where = new_crash_location()
    with Simulator(prepare(ISO, ["experiment.stop=0.01"]).system, where=where) as simulator:
        assert FMU_CALLS[int(where[2])] == "fmi2Instantiate" and where[0] == len(simulator.system.components) - 1
        simulator.run(into=None)
        assert where[0] == -1 and int(where[2]) == STEPPING
    assert FMU_CALLS[int(where[2])] == "fmi2FreeInstance"


# ---- Ctrl-C as a command ends ------------------------------------------------------------------------

def test_a_stop_signal_after_the_command_is_ignored(fmus, tmp_path):
    """Once main has decided the exit code, the stop handler stands down: a Ctrl-C in the window
    before the interpreter exits raises nothing (no traceback, the command's own code)."""
    previous = signal.signal(signal.SIGINT, raise_interrupted)
    try:
        assert main(["run", ISO, *QUICK, "--out", str(tmp_path / "r")]) == 0
        assert command.finished
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)  # the handler runs here, and must not raise
    finally:
        signal.signal(signal.SIGINT, previous)
        command.finished = False


def test_ctrl_c_while_the_summary_is_printed_says_the_results_are_complete(fmus, tmp_path, monkeypatch, capsys):
    import orchestrator.study.run as run_module

    summary = run_module.summary

    def interrupted_while_printing(*args):  # noqa: ANN002, ANN202
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)
        return summary(*args)

    monkeypatch.setattr(run_module, "summary", interrupted_while_printing)
    assert main(["run", ISO, *QUICK, "--out", str(tmp_path / "r")]) == 130
    err = capsys.readouterr().err
    assert "interrupted (Ctrl-C) as the run ended: its results are complete and written" in err
    assert "Traceback" not in err and (tmp_path / "r" / "run.json").is_file()


# ---- cosim optimize: Ctrl-C at a terminal, SIGTERM to cosim alone ------------------------------------

def test_ctrl_c_typed_at_a_terminal_stops_an_optimization(tmp_path):
    """^C typed into cosim's terminal (a pty) while it optimizes, cosim started with SIGINT ignored:
    it stops within a couple of seconds with one line saying how to resume, and exits 130."""
    argv = [*COSIM, "optimize", str(FIXTURE_CONFIGS / "optimize_zdt1.yaml"), "--allow-code", "--workers", "2",
            "--out", str(tmp_path / "o"), "--set", "algorithm.n_gen=100000"]
    pid, fd = pty.fork()
    if pid == 0:  # the child: cosim in the pty's foreground process group
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        os.chdir(project_root())
        os.execv(sys.executable, argv)
    output, sent = b"", None
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        ready, _, _ = select.select([fd], [], [], 0.05)
        if ready:
            try:
                chunk = os.read(fd, 4096)
            except OSError:
                break
            if not chunk:
                break
            output += chunk
        if sent is None and b"gen    2/" in output:
            os.write(fd, b"\x03")
            sent = time.monotonic()
    _, status = os.waitpid(pid, 0)
    os.close(fd)
    text = output.decode(errors="replace")
    assert sent is not None, text
    assert os.waitstatus_to_exitcode(status) == 130, text
    assert time.monotonic() - sent < 5.0
    assert "Traceback" not in text and text.count("interrupted (Ctrl-C)") == 1 and "--resume" in text, text


def test_sigterm_to_optimize_alone_leaves_no_worker_and_no_unpacked_fmu(fmus, tmp_path):
    """SIGTERM to the driver alone while its workers' FMU sleeps in fmi2DoStep: exit 143 with one
    line, and no worker process, staging folder or unpacked FMU of any of them is left."""
    config = tmp_path / "hang.yaml"
    config.write_text(f"include: {FIXTURE_CONFIGS / 'optimize_crash_probe.yaml'}\n"
                      "base_overrides: [components.probe.parameters.hang_after=0.5]\n"
                      "evaluation: {timeout: 300.0}\n")
    process = start(["optimize", str(config), "--workers", "2", "--out", "o"], tmp_path)
    wait_for(lambda: len(group_members(process.pid)) >= 4, 120)  # driver, resource tracker, two workers
    wait_for(lambda: len([p for pid in group_members(process.pid)
                          for p in Path(tempfile.gettempdir()).glob(f"cosim-{pid}-crash_probe-*")]) >= 2, 120)
    time.sleep(2.0)  # the workers evaluate, and hang at t = 0.5 s
    pids = group_members(process.pid)
    process.send_signal(signal.SIGTERM)
    out, err = process.communicate(timeout=30)
    assert process.returncode == 143, err
    assert "interrupted (SIGTERM)" in err and "Traceback" not in err + out and err.strip().count("\n") == 0, err
    assert_nothing_left(process.pid, pids, tmp_path)


# ---- where the results go when something takes them ----------------------------------------------------

@pytest.mark.parametrize("link", ["to an empty folder", "dangling"])
def test_an_out_that_becomes_a_symbolic_link_during_the_run_publishes_beside_it(link, fmus, tmp_path, monkeypatch,
                                                                               capsys):
    import orchestrator.study.run as run_module

    elsewhere = tmp_path / "elsewhere"
    if link == "to an empty folder":
        elsewhere.mkdir()
    simulate = run_module._simulate

    def link_made_meanwhile(*args):  # noqa: ANN002, ANN202
        outcome = simulate(*args)
        (tmp_path / "r").symlink_to(elsewhere)
        (tmp_path / "r-2").symlink_to(tmp_path / "nowhere")  # a taken sibling name too
        return outcome

    monkeypatch.setattr(run_module, "_simulate", link_made_meanwhile)
    monkeypatch.chdir(tmp_path)
    assert main(["run", ISO, *QUICK, "--out", "r"]) == 1
    err = capsys.readouterr().err
    assert "--out r was taken" in err and "r-3" in err, err
    assert (tmp_path / "r").is_symlink() and (tmp_path / "r-2").is_symlink()
    assert not elsewhere.exists() or not any(elsewhere.iterdir())
    assert (tmp_path / "r-3" / "run.json").is_file()


def test_stdout_on_a_full_device_is_said_on_stderr_not_bad_input(fmus, tmp_path):
    """The result folder is written whole; the report to stdout is lost: exit 1, one line naming stdout."""
    with open("/dev/full", "w") as full:
        done = subprocess.run([*COSIM, "run", ISO, *QUICK, "--out", "r"], cwd=tmp_path, stdout=full,
                              stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": str(project_root())})
    assert done.returncode == 1, done.stderr
    assert done.stderr.startswith("error: stdout:") and "No space left on device" in done.stderr
    assert done.stderr.strip().count("\n") == 0 and "Traceback" not in done.stderr
    assert (tmp_path / "r" / "run.json").is_file() and (tmp_path / "r" / "timeseries.parquet").is_file()


def test_stdout_to_a_reader_that_left_is_no_failure(fmus, tmp_path):
    read, write = os.pipe()
    os.close(read)  # `cosim run ... | head -c 0`: the reader is gone before cosim writes
    done = subprocess.run([*COSIM, "run", ISO, *QUICK, "--out", "r"], cwd=tmp_path, stdout=write,
                          stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": str(project_root())})
    os.close(write)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    assert (tmp_path / "r" / "run.json").is_file()


def test_the_progress_bar_says_setting_up_before_the_first_step():
    import io

    from orchestrator.study import run as run_module

    stream = io.StringIO()
    bar = run_module.ProgressBar(stream, "x")
    bar.started -= 10.0
    bar(0, 1000)
    assert "nan" not in stream.getvalue() and "setting up" in stream.getvalue()
