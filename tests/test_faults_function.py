"""A pure-function problem's module is imported, and its function called once at the lower bounds,
in a child process before any worker starts: whatever the function does there (end the process,
crash, raise KeyboardInterrupt, change the working folder, hang, answer something that is not a
finite number) is bad input (exit 2) naming the function and what it did, and nothing is written."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from orchestrator.cli import main

FUNCTIONS = '''
import ctypes
import math
import os
import time

import numpy as np

if os.environ.get("FUNCTION_MODULE_ON_IMPORT") == "exit":
    os._exit(4)
if os.environ.get("FUNCTION_MODULE_ON_IMPORT") == "chdir":
    os.chdir("elsewhere")
if os.environ.get("FUNCTION_MODULE_ON_IMPORT") == "ctrl-c":
    raise KeyboardInterrupt


def exit_0(x):
    os._exit(0)


def exit_3(x):
    os._exit(3)


def segfault(x):
    ctypes.string_at(0)


def ctrl_c(x):
    raise KeyboardInterrupt


def system_exit(x):
    raise SystemExit(5)


def moves(x):
    os.chdir("elsewhere")
    return [float(x[0]), float(x[1])]


def hangs(x):
    time.sleep(1000)


def nan(x):
    return [math.nan, 1.0]


def inf(x):
    return np.array([1.0, np.inf])


def overflow(x):
    return [10**400, 1.0]


def texts(x):
    return ["1.0", "2.0"]


def bools(x):
    return [True, False]


def dict_of_text(x):
    return {"f1": 1.0, "f2": "2"}


def numbers(x):
    return {"f1": int(x[0] > 0.5), "f2": np.float32(1.0 - x[0] + x[1])}
'''


def function_problem(folder: Path, monkeypatch, function: str) -> tuple[list[str], str]:  # noqa: ANN001
    """The argv of an optimization of `function` of a module written into `folder` (its working
    folder, with an empty sibling 'elsewhere'), and the module's name."""
    module = f"function_faults_{abs(hash(str(folder))) % 10**8}"
    (folder / f"{module}.py").write_text(FUNCTIONS)
    (folder / "elsewhere").mkdir()
    monkeypatch.syspath_prepend(str(folder))
    (folder / "f.yaml").write_text(
        f"function: {module}:{function}\n"
        "variables: [{name: a, lower: 0, upper: 1, drives: [f.x1]}, {name: b, lower: 0, upper: 1, drives: [f.x2]}]\n"
        "objectives: [f1, f2]\nalgorithm: {pop_size: 4, n_gen: 1}\nevaluation: {timeout: 1}\n")
    monkeypatch.chdir(folder)
    return ["optimize", "f.yaml", "--allow-code", "--workers", "1", "--out", "o"], module


def assert_refused(argv: list[str], module: str, folder: Path, says: list[str], capsys) -> None:  # noqa: ANN001
    """Exit 2, one line saying `says`, no --out folder, the working folder and its files as they
    were, and the function's module never imported into cosim's own process."""
    before = sorted(p.name for p in folder.rglob("*"))
    result = main(argv)
    captured = capsys.readouterr()
    message = captured.err + captured.out
    assert result == 2, message
    assert "Traceback" not in message and "internal error" not in message, message
    assert len(message.strip().splitlines()) == 1, message
    for needle in [f"function: {module}:", *says]:
        assert needle in message, f"{needle!r} not in: {message}"
    assert Path.cwd() == folder
    assert not (folder / "o").exists() and not (folder / "elsewhere" / "o").exists()
    assert sorted(p.name for p in folder.rglob("*")) == before
    assert module not in sys.modules


@pytest.mark.parametrize("function, says", [
    ("exit_0", [":exit_0 ended the process with exit code 0", "called at the lower bounds [0.0, 0.0]"]),
    ("exit_3", [":exit_3 ended the process with exit code 3", "called at the lower bounds"]),
    ("segfault", [":segfault crashed with signal SIGSEGV", "called at the lower bounds"]),
    ("ctrl_c", [":ctrl_c raised KeyboardInterrupt", "called at the lower bounds"]),
    ("system_exit", [":system_exit called sys.exit(5)", "called at the lower bounds"]),
    ("moves", [":moves changed the working folder to", "elsewhere", "must leave it as it was"]),
    ("hangs", [":hangs did not return within 1 s (evaluation.timeout)", "called at the lower bounds"]),
], ids=["os-exit-0", "os-exit-3", "segfault", "keyboard-interrupt", "system-exit", "chdir", "hang"])
def test_what_the_function_does_at_the_first_call_is_bad_input(function, says, tmp_path, capsys, monkeypatch):
    argv, module = function_problem(tmp_path, monkeypatch, function)
    assert_refused(argv, module, tmp_path, says, capsys)


@pytest.mark.parametrize("on_import, says", [
    ("exit", ["ended the process with exit code 4", "while its module", "was imported"]),
    ("chdir", ["changed the working folder to", "elsewhere", "was imported"]),
    ("ctrl-c", [":numbers raised KeyboardInterrupt", "was imported"]),
], ids=["exit", "chdir", "keyboard-interrupt"])
def test_what_the_module_does_when_imported_is_bad_input(on_import, says, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("FUNCTION_MODULE_ON_IMPORT", on_import)
    argv, module = function_problem(tmp_path, monkeypatch, "numbers")
    assert_refused(argv, module, tmp_path, says, capsys)


@pytest.mark.parametrize("function, says", [
    ("nan", ["answered f1 = nan", "called at the lower bounds", "expected a finite number"]),
    ("inf", ["answered f2 = inf", "expected a finite number"]),
    ("overflow", ["answered f1 = an int of 1,329 bits (too large for a float)", "expected a finite number"]),
    ("texts", ["answered f1 = '1.0' (str), not a number", "expected an int or a float"]),
    ("bools", ["answered f1 = True (bool), not a number", "a bool or a text is not taken as one"]),
    ("dict_of_text", ["answered f2 = '2' (str), not a number"]),
], ids=["nan", "inf", "overflow", "texts", "bools", "dict-of-text"])
def test_an_answer_that_is_not_a_finite_number_is_bad_input(function, says, tmp_path, capsys, monkeypatch):
    argv, module = function_problem(tmp_path, monkeypatch, function)
    assert_refused(argv, module, tmp_path, says, capsys)


def test_ints_and_numpy_numbers_are_numbers(tmp_path, capsys, monkeypatch):
    argv, _ = function_problem(tmp_path, monkeypatch, "numbers")
    assert main(argv) == 0, capsys.readouterr().err
    assert (tmp_path / "o" / "evaluations.sqlite").is_file()
    assert os.getcwd() == str(tmp_path)
