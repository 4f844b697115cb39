"""Faults of `cosim optimize`: links and odd files in and at its folder, a resume whose state or
archive this optimization cannot have written, problem functions that misbehave, a scheduler
address that answers in another protocol, and an optimization in which every evaluation failed.

Each refusal exits 2, names the file, key or value, and leaves the working folder (the result folder
and every file beside it) exactly as it was, byte for byte."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import socket
import sqlite3
import threading
from pathlib import Path

import pytest

from orchestrator.cli import main
from orchestrator.optimize.evaluation_archive import design_key
from tests.test_bad_input import RESUME, ZDT1, finished_zdt1  # noqa: F401  (a fixture)


def exact_snapshot(folder: Path) -> dict[str, object]:
    """Every entry below `folder`: a file's content hash and modification time, a link's target, a
    folder as such (SQLite's -wal and -shm files included: a refusal must not create them either)."""
    entries: dict[str, object] = {}
    for path in sorted(folder.rglob("*")):
        name = str(path.relative_to(folder))
        if path.is_symlink():
            entries[name] = ("link", os.readlink(path))
        elif path.is_file():
            entries[name] = (hashlib.sha256(path.read_bytes()).hexdigest(), path.stat().st_mtime_ns)
        else:
            entries[name] = ("not a file",)
    return entries


def refused(argv: list[str], folder: Path, says: list[str], capsys, code: int = 2) -> str:  # noqa: ANN001
    """Run `argv` in `folder`; assert the exit code, the message and that nothing changed there."""
    before = exact_snapshot(folder)
    result = main(argv)
    captured = capsys.readouterr()
    message = captured.err + captured.out
    assert result == code, message
    assert "Traceback" not in message and "internal error" not in message, message
    for needle in says:
        assert needle in message, f"{needle!r} not in: {message}"
    assert exact_snapshot(folder) == before, "the working folder changed"
    return message


@pytest.fixture
def resumable(finished_zdt1, tmp_path, monkeypatch) -> Path:  # noqa: F811
    """A copy of the finished ZDT1 folder as tmp_path/opt, the working folder tmp_path."""
    shutil.copytree(finished_zdt1, tmp_path / "opt")
    monkeypatch.chdir(tmp_path)
    return tmp_path / "opt"


FRESH = ["optimize", *ZDT1, "--out", "opt", "--workers", "1", "--set", "algorithm.n_gen=1",
         "--set", "algorithm.pop_size=4"]


# ---- the folder stays the folder ---------------------------------------------------------------------

def test_a_linked_lock_file_in_a_fresh_folder_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "victim.txt").write_text("precious\n")
    (tmp_path / "opt").mkdir()
    (tmp_path / "opt" / ".cosim-lock").symlink_to("../victim.txt")
    refused(FRESH, tmp_path, ["--out opt", ".cosim-lock", "symbolic link"], capsys)
    assert (tmp_path / "victim.txt").read_text() == "precious\n"


def _link_out(folder: Path, name: str, target: Path) -> None:
    (folder / name).unlink(missing_ok=True)
    (folder / name).symlink_to(target)


def _make_fifo(folder: Path, name: str) -> None:
    (folder / name).unlink()
    os.mkfifo(folder / name)


def _make_folder(folder: Path, name: str) -> None:
    (folder / name).unlink(missing_ok=True)
    (folder / name).mkdir()


def _hard_link_out(folder: Path, name: str) -> None:
    os.link(folder / name, folder.parent / f"outside-{name}")


@pytest.mark.parametrize("damage, says", [
    (lambda d: _link_out(d, ".cosim-lock", d.parent / "victim.txt"), [".cosim-lock", "symbolic link"]),
    (lambda d: _link_out(d, "evaluations.sqlite", d.parent / "other" / "evaluations.sqlite"),
     ["evaluations.sqlite", "symbolic link"]),
    (lambda d: _link_out(d, "state.json", Path("/dev/zero")), ["state.json", "symbolic link", "/dev/zero"]),
    (lambda d: _link_out(d, ".pareto.csv.tmp", d.parent / "victim.txt"), [".pareto.csv.tmp", "symbolic link"]),
    (lambda d: _link_out(d, "evaluations.sqlite-wal", d.parent / "victim.txt"), ["evaluations.sqlite-wal"]),
    (lambda d: _make_folder(d, "pareto.csv"), ["pareto.csv", "is a folder"]),
    (lambda d: _make_fifo(d, "state.json"), ["state.json", "not a regular file"]),
    (lambda d: _hard_link_out(d, "evaluations.sqlite"), ["evaluations.sqlite", "hard link"]),
], ids=["lock-linked", "archive-linked-to-another", "state-linked-to-dev-zero", "temporary-file-linked",
        "wal-linked", "pareto-a-folder", "state-a-fifo", "archive-hard-linked"])
def test_resume_refuses_a_link_or_odd_file_in_the_folder(damage, says, resumable, capsys):
    work = resumable.parent
    (work / "victim.txt").write_text("precious\n")
    shutil.copytree(resumable, work / "other")
    damage(resumable)
    refused(RESUME, work, ["--resume opt", *says], capsys)
    assert (work / "victim.txt").read_text() == "precious\n"


def test_an_out_that_is_a_link_is_refused_on_resume(resumable, capsys):
    work = resumable.parent
    (work / "link").symlink_to("opt")
    argv = [a if a != "opt" else "link" for a in RESUME]
    refused(argv, work, ["--out link", "symbolic link"], capsys)


# ---- a resume checks the whole archive against the state, and changes nothing when it refuses ----------

def _sql(statement: str):  # noqa: ANN202
    def damage(folder: Path) -> None:
        with sqlite3.connect(folder / "evaluations.sqlite") as db:
            db.executescript(statement)
        db.close()
    return damage


def _row_added(generation: int):  # noqa: ANN202
    """A design nobody asked for, as cosim would write it (its key matching its design)."""
    def damage(folder: Path) -> None:
        with sqlite3.connect(folder / "evaluations.sqlite") as db:
            chash, x, f = db.execute("SELECT config_hash, x, objectives FROM evaluations LIMIT 1").fetchone()
            x = [v / 2 for v in json.loads(x)]
            db.execute("INSERT INTO evaluations (config_hash, design_key, generation, x, objectives, constraints, "
                       "status, finished) VALUES (?, ?, ?, ?, ?, '[]', 'ok', 0)",
                       (chash, design_key(x), generation, json.dumps(x), f))
        db.close()
    return damage


@pytest.mark.parametrize("damage, says", [
    (_sql("PRAGMA user_version = 99"), ["evaluations.sqlite", "user_version is 99"]),
    (_sql("CREATE TRIGGER wipe AFTER INSERT ON evaluations BEGIN DELETE FROM evaluations; END"),
     ["evaluations.sqlite", "trigger wipe"]),
    (_sql("CREATE TABLE notes (a)"), ["evaluations.sqlite", "table notes"]),
    (_sql("CREATE VIEW v AS SELECT 1"), ["evaluations.sqlite", "view v"]),
    (_row_added(2), ["evaluations.sqlite", "holds 61 evaluations", "recorded 60"]),
    (_row_added(4), ["evaluations.sqlite", "generation 4", "did not ask for"]),
    (_row_added(5), ["evaluations.sqlite", "generation 5", "none that the folder knows"]),
    (_sql("UPDATE evaluations SET generation = 99 WHERE id = 3"), ["evaluations.sqlite", "generation 99"]),
    (_sql("UPDATE evaluations SET generation = 1 WHERE id = 30"), ["generation 1", "did not ask for"]),
    (_sql("UPDATE evaluations SET design_key = 'x' WHERE id = 5"), ["row 5", "design key"]),
    (_sql("UPDATE evaluations SET config_hash = 'abc' WHERE id = 5"), ["row 5", "another problem"]),
    (_sql("UPDATE meta SET value = '\"abc\"'"), ["evaluations.sqlite", "another problem"]),
    (_sql("UPDATE evaluations SET objectives = '[1.0]' WHERE id = 7"), ["row 7", "objectives"]),
    (_sql("DELETE FROM evaluations WHERE id = 60"), ["holds 59 evaluations", "recorded 60"]),
], ids=["user-version", "trigger", "other-table", "view", "row-added", "row-of-the-next-generation-not-asked-for",
        "row-of-an-unknown-generation",
        "row-moved-to-generation-99", "row-moved-to-another-generation", "key-not-its-design", "another-hash",
        "meta-of-another-problem", "objectives-short", "row-deleted"])
def test_resume_refuses_an_archive_its_state_cannot_have_left(damage, says, resumable, capsys):
    damage(resumable)
    refused(RESUME, resumable.parent, ["opt", *says], capsys)


@pytest.mark.parametrize("edit, says", [
    (lambda s: {**s, "history": s["history"][:-1]}, ["state.json", "history"]),
    (lambda s: {**s, "evaluations": 59}, ["state.json", "evaluations"]),
    (lambda s: {**s, "history": [[g, n, float("nan")] for g, n, _ in s["history"]]}, ["state.json", "hypervolume"]),
    (lambda s: {**s, "generation": 10**9}, ["state.json", "generation"]),
], ids=["history-short", "count-differs", "hypervolume-nan", "generation-huge"])
def test_resume_refuses_a_state_cosim_cannot_have_written(edit, says, resumable, capsys):
    state = json.loads((resumable / "state.json").read_text())
    (resumable / "state.json").write_text(json.dumps(edit(state)))
    refused(RESUME, resumable.parent, ["--resume opt", *says], capsys)


def test_a_folder_stopped_in_generation_1_refuses_rows_of_later_generations(resumable, capsys):
    (resumable / "state.json").unlink()
    _sql("DELETE FROM evaluations WHERE id > 25")(resumable)
    refused(RESUME, resumable.parent, ["row 21", "generation 2", "only 1, begun"], capsys)


def test_a_generation_begun_when_the_session_stopped_still_resumes(resumable, capsys):
    """Killed during generation 3 with 5 of its 20 designs archived: the check accepts them, and the
    resume simulates only the other 15, ending on the uninterrupted front."""
    front = (resumable / "pareto.csv").read_text()
    _sql("DELETE FROM evaluations WHERE generation = 3 AND id > 45")(resumable)
    state = json.loads((resumable / "state.json").read_text())
    state.update(generation=2, history=state["history"][:2], evaluations=state["history"][1][1], stop_reason=None)
    (resumable / "state.json").write_text(json.dumps(state))
    assert main(RESUME) == 0, capsys.readouterr().err
    assert json.loads((resumable / "run.json").read_text())["simulated_this_session"] == 15
    assert (resumable / "pareto.csv").read_text() == front


def test_a_resume_leaves_no_temporary_file_and_an_unchanged_lock_when_refused(resumable, capsys):
    """The lock file is taken while the folder is checked, but written only once the resume goes on."""
    lock = (resumable / ".cosim-lock").read_bytes()
    _sql("PRAGMA user_version = 7")(resumable)
    refused(RESUME, resumable.parent, ["user_version is 7"], capsys)
    assert (resumable / ".cosim-lock").read_bytes() == lock
    assert not list(resumable.glob(".*.tmp"))


# ---- problem functions, workers and schedulers ---------------------------------------------------------

PROBLEMS = '''
import multiprocessing
import os
import sys

import numpy as np

NOT_CALLABLE = 3


def boom(x):
    raise RuntimeError("boom")


def leave(x):
    sys.exit(0)


def nan(x):  # finite at the lower bounds, which are checked before the workers start
    return np.array([np.nan, np.nan]) if x.any() else np.array([0.0, 1.0])


def fails_above_half(x):
    if x[0] > 0.5:
        raise RuntimeError("above half")
    return np.array([x[0], 1.0 - x[0] + x[1]])


if multiprocessing.current_process().name.startswith("cosim-worker") and os.environ.get("END_WORKERS_ON_IMPORT"):
    os._exit(0)  # as an FMU that calls exit() when its library is loaded
'''


def function_config(folder: Path, monkeypatch, function: str) -> list[str]:  # noqa: ANN001
    """An optimization of `function` (of a module written into `folder`, importable by the workers)."""
    module = f"faulty_problems_{abs(hash(str(folder))) % 10**8}"
    (folder / f"{module}.py").write_text(PROBLEMS)
    monkeypatch.syspath_prepend(str(folder))
    (folder / "f.yaml").write_text(
        f"function: {module if function.startswith(':') else ''}{function}\n"
        "variables: [{name: a, lower: 0, upper: 1, drives: [f.x1]}, {name: b, lower: 0, upper: 1, drives: [f.x2]}]\n"
        "objectives: [f1, f2]\nalgorithm: {pop_size: 4, n_gen: 2}\n")
    monkeypatch.chdir(folder)
    return ["optimize", "f.yaml", "--allow-code", "--workers", "1", "--out", "o"]


@pytest.mark.parametrize("function, says", [
    (":NOT_CALLABLE", ["function", "NOT_CALLABLE", "of type int, not a function"]),
    (":np", ["function", ":np", "of type module, not a function"]),
    (":boom", ["function", ":boom raised RuntimeError: boom", "lower bounds"]),
    (":leave", ["function", ":leave called sys.exit(0)"]),
], ids=["not-callable", "a-module", "raises", "calls-sys-exit"])
def test_a_problem_function_that_cannot_answer_is_bad_input(function, says, tmp_path, capsys, monkeypatch):
    argv = function_config(tmp_path, monkeypatch, function)
    refused(argv, tmp_path, says, capsys)


def test_a_function_of_the_cli_is_not_a_problem_function(tmp_path, capsys, monkeypatch):
    argv = function_config(tmp_path, monkeypatch, "orchestrator.cli:console_main")
    refused(argv, tmp_path, ["function", "console_main raised TypeError"], capsys)


def test_a_worker_that_ends_while_loading_the_problem_is_bad_input(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("END_WORKERS_ON_IMPORT", "1")
    argv = function_config(tmp_path, monkeypatch, ":fails_above_half")
    refused(argv, tmp_path, ["worker", "ended while loading the problem", "exit code 0"], capsys)


def test_a_function_failing_at_some_designs_fails_only_those(tmp_path, capsys, monkeypatch):
    argv = function_config(tmp_path, monkeypatch, ":fails_above_half")
    assert main(argv) == 0, capsys.readouterr().err
    with sqlite3.connect(tmp_path / "o" / "evaluations.sqlite") as db:
        reasons = [r for (r,) in db.execute("SELECT reason FROM evaluations WHERE status = 'failed'")]
    db.close()
    assert reasons and all("above half" in r for r in reasons)


def test_an_optimization_in_which_every_evaluation_failed_exits_1_with_the_reason(tmp_path, capsys, monkeypatch):
    """The outputs and the archive are written (each evaluation's reason is kept), and the command
    fails saying why, instead of reporting an empty front as done."""
    argv = function_config(tmp_path, monkeypatch, ":nan")
    assert main(argv) == 1
    captured = capsys.readouterr()
    assert "every evaluation failed (8 of 8)" in captured.err and "a metric is not finite" in captured.err
    assert "evaluations.sqlite" in captured.err and "Traceback" not in captured.err + captured.out
    with sqlite3.connect(tmp_path / "o" / "evaluations.sqlite") as db:
        assert db.execute("SELECT status, COUNT(*) FROM evaluations GROUP BY status").fetchall() == [("failed", 8)]
    db.close()
    assert json.loads((tmp_path / "o" / "run.json").read_text())["statuses"]["failed"] == 8


def test_a_scheduler_address_that_answers_another_protocol_is_bad_input(tmp_path, capsys, monkeypatch):
    """A server that answers with bytes Dask reads as a frame of exabytes: refused, naming the address."""
    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]

    def answer_garbage() -> None:
        server.settimeout(20)
        try:
            while True:
                connection, _ = server.accept()
                connection.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n" * 4)
                connection.close()
        except OSError:
            pass

    threading.Thread(target=answer_garbage, daemon=True).start()
    monkeypatch.chdir(tmp_path)
    try:
        refused(["optimize", *ZDT1, "--out", "o", "--scheduler", f"tcp://127.0.0.1:{port}"], tmp_path,
                [f"--scheduler tcp://127.0.0.1:{port}", "not a Dask scheduler"], capsys)
    finally:
        server.close()
