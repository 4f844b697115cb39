"""The master's two halves: the compiled loop's structs and failure names against their Python
mirrors (the handshake compiled.py makes when it loads the library), and the compiled and reference
masters ending a run the same way, row for row, whatever ends it."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from orchestrator.errors import BuildError
from orchestrator.master import Simulator
from orchestrator.master.compiled import LAYOUT_VERSION, MIRRORS, check_layout, load_library
from orchestrator.master.result import Failure
from orchestrator.paths import configs_dir
from orchestrator.study.run import prepare

ISO_F = configs_dir() / "runs" / "passive_iso_f.yaml"


class FakeLibrary:
    """The handshake functions of the compiled loop, answering what a test wants."""

    def __init__(self, version: int = LAYOUT_VERSION, sizes: dict[str, int] | None = None,
                 failures: list[str] | None = None) -> None:
        self.version = version
        self.sizes = sizes or {m.__name__: ctypes.sizeof(m) for m in MIRRORS}
        self.failures = [f.name for f in Failure] if failures is None else failures

    def cosim_layout_version(self) -> int:
        return self.version

    def cosim_struct_size(self, name: bytes) -> int:
        return self.sizes.get(name.decode(), 0)

    def cosim_failure_name(self, k: int) -> bytes | None:
        return self.failures[k].encode() if k < len(self.failures) else None


def test_the_compiled_structs_and_failures_are_those_of_the_python_mirrors():
    library = load_library()  # checks on loading; again here, to say what is checked
    check_layout(library)
    assert library.cosim_layout_version() == LAYOUT_VERSION
    for mirror in MIRRORS:
        assert library.cosim_struct_size(mirror.__name__.encode()) == ctypes.sizeof(mirror), mirror.__name__
    assert [library.cosim_failure_name(f.value).decode() for f in Failure] == [f.name for f in Failure]
    assert library.cosim_failure_name(len(Failure)) is None
    assert check_layout(FakeLibrary()) is None


def test_a_mirror_that_differs_from_its_c_struct_is_refused_with_a_clear_message():
    with pytest.raises(BuildError, match=f"layout version {LAYOUT_VERSION + 1} in C, {LAYOUT_VERSION} in Python"):
        check_layout(FakeLibrary(version=LAYOUT_VERSION + 1))
    sizes = {m.__name__: ctypes.sizeof(m) for m in MIRRORS}
    sizes["Outcome"] += 8
    with pytest.raises(BuildError, match=r"struct Outcome is \d+ bytes in C and \d+ bytes in Python"):
        check_layout(FakeLibrary(sizes=sizes))

    class Recorder(ctypes.Structure):  # a mirror that lost a field
        _fields_ = [("n_signals", ctypes.c_int)]

    with pytest.raises(BuildError, match="native_loop.c and its ctypes mirrors in compiled.py disagree: struct Recorder"):
        check_layout(load_library(), (Recorder,))
    with pytest.raises(BuildError, match="failures are .*'TIMEOUT'.* in C"):
        check_layout(FakeLibrary(failures=[f.name for f in Failure] + ["TIMEOUT"]))


def _both_masters(overrides: list[str], progress=None):  # noqa: ANN001, ANN202
    prepared = prepare(ISO_F, overrides)
    with Simulator(prepared.system) as simulator:
        return simulator.run(progress=progress), simulator.run(master="reference", progress=progress)


def _same(native, reference) -> None:  # noqa: ANN001
    assert (native.status, native.reason, native.steps) == (reference.status, reference.reason, reference.steps)
    assert native.failure_time == reference.failure_time
    assert np.array_equal(native.time, reference.time)
    assert np.array_equal(native.values, reference.values)


def test_both_masters_stop_at_a_left_limit_alike_and_record_the_step_that_left_it():
    """passive_iso_f.yaml with a tight roll limit and every third step recorded: both masters stop
    at the same step with the same reason, and the last row is the step that left the limit."""
    native, reference = _both_masters(["experiment.stop=3", "record.decimation=3",
                                       "experiment.limits={body.roll: [-0.001, 0.001]}"])
    assert native.status == "failed" and "body.roll left its limits [-0.001, 0.001]" in native.reason
    assert native.time[-1] == native.failure_time == pytest.approx(native.steps * 1e-3)
    _same(native, reference)


def test_both_masters_cancel_alike_and_record_the_step_where_they_stopped():
    """A progress callback that asks to stop is called every 1000 steps: both masters stop at step
    1000 (t = 1 s) and, with every third step recorded, add the row of t = 1 s."""
    native, reference = _both_masters(["experiment.stop=1.5", "record.decimation=3"],
                                      progress=lambda step, total: step >= 1000)
    assert native.status == "cancelled" and native.reason == "cancelled at t = 1 s"
    assert native.steps == 1000 and native.time[-1] == pytest.approx(1.0) and len(native.time) == 1 + 333 + 1
    _same(native, reference)
