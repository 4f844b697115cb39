"""One run in a child process, so that an FMU that crashes (a segfault in native code) ends the run,
not the program: the parent reports the FMU, the time and the signal, and keeps the series the
master had recorded into memory both processes share.

Linux and macOS only (`fork`): the child inherits the built system and loads the FMUs itself.
"""

from __future__ import annotations

import ctypes
import faulthandler
import mmap
import multiprocessing as mp
import os
import signal
import sys
from dataclasses import replace
from typing import Callable

import numpy as np

from orchestrator.errors import InputError, SimulationError
from orchestrator.master import RecordBuffers, RunResult, Simulator
from orchestrator.stop_signals import STOP_SIGNALS
from orchestrator.system import System

POLL_SECONDS = 0.2
_PR_SET_PDEATHSIG = 1


def _end_with_parent() -> None:
    """Linux: the kernel kills this child if the parent dies (SIGKILL, a crash), in set-up too."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):
            pass


def _child(system: System, master: str, memory: mmap.mmap, connection) -> None:  # noqa: ANN001
    faulthandler.disable()  # a crash is reported by the parent, not as a dump of this process's stack
    parent = os.getppid()
    _end_with_parent()
    stop = [False]  # a stop signal (the terminal's, or the parent's): end the run at the next progress call
    for signum in STOP_SIGNALS:
        signal.signal(signum, lambda signum, frame: stop.__setitem__(0, True))

    def stopping(step: int, total: int) -> bool:
        if os.getppid() != parent:  # the parent is gone: nobody will read the series
            stop[0] = True
        return stop[0]

    try:
        buffers = RecordBuffers.allocate(system, memory)
        with Simulator(system) as simulator:
            result = simulator.run(master=master, progress=stopping, into=buffers)
            if stop[0] and result.status == "cancelled":
                result.status = "interrupted"
                result.reason = f"interrupted at t = {result.failure_time:.6g} s"
        rows = len(result.time)  # the series is in the shared memory already: send only what describes it
        connection.send(("result", replace(result, time=np.empty(0), values=np.empty((0, 0)), strings=[]), rows))
    except InputError as e:
        connection.send(("input", str(e)))
    except SimulationError as e:
        connection.send(("simulation", str(e)))
    except BaseException as e:  # noqa: BLE001 (reported by the parent as an internal error)
        connection.send(("internal", f"{type(e).__name__}: {e}"))
    finally:
        connection.close()
        os._exit(0)  # no interpreter teardown: the parent owns the temporary folders


def run_isolated(system: System, master: str = "native",
                 progress: Callable[[float], None] | None = None,
                 interrupted: Callable[[], bool] = lambda: False,
                 while_running: Callable[[], None] | None = None) -> RunResult:
    """The run's result; a crash of the child is a failed run (status 'failed', the FMU, the signal
    and the time in the reason) with the series recorded up to it. `progress(fraction)` is called
    about five times a second; when `interrupted()` turns true the child is asked to stop (SIGINT); the child ends
    with the parent.
    `while_running()` is called once the child has started (work of the parent's that can overlap the run)."""
    memory = mmap.mmap(-1, max(RecordBuffers.size(system), 1))
    buffers = RecordBuffers.allocate(system, memory)
    context = mp.get_context("fork")
    receiver, sender = context.Pipe(duplex=False)
    process = context.Process(target=_child, args=(system, master, memory, sender), name="cosim-run")
    process.start()
    sender.close()
    if while_running:
        while_running()
    experiment = system.config.experiment
    span = experiment.stop - experiment.start
    try:
        message = _wait(process, receiver, buffers, experiment, span, progress, interrupted)
    finally:
        if process.is_alive():  # the parent is leaving (a second Ctrl-C): the child goes too
            process.kill()
        process.join()
    rows = int(np.argmax(np.isnan(buffers.record_time))) if np.isnan(buffers.record_time).any() else \
        len(buffers.record_time)
    if message is None:
        return _crashed(system, buffers, rows, process.exitcode)
    return _received(system, buffers, message)


def _wait(process, receiver, buffers: RecordBuffers, experiment, span: float,  # noqa: ANN001
          progress: Callable[[float], None] | None, interrupted: Callable[[], bool]) -> tuple | None:
    """The child's message, or None if it died without one."""
    asked_to_stop = False
    message = None
    while message is None:
        if receiver.poll(POLL_SECONDS):
            try:
                message = receiver.recv()
            except EOFError:  # the child died without a word
                break
        elif not process.is_alive() and not receiver.poll(0):  # else it wrote just before it ended: read on
            break
        if interrupted() and not asked_to_stop:
            try:
                os.kill(process.pid, signal.SIGINT)
            except ProcessLookupError:  # it has ended already (and is_alive() reaped it): its message is read on
                pass
            asked_to_stop = True
        if progress and np.isfinite(buffers.where[1]):
            progress(min(1.0, (buffers.where[1] - experiment.start) / span))
    return message


def _received(system: System, buffers: RecordBuffers, message: tuple) -> RunResult:
    kind = message[0]
    if kind == "input":
        raise InputError(message[1])
    if kind == "simulation":
        raise SimulationError(message[1])
    if kind == "internal":
        raise RuntimeError(message[1])
    result, rows = message[1], message[2]
    result.time = buffers.record_time[:rows].copy()
    result.values = buffers.record[:rows, : len(system.recorded)].copy()
    result.strings = buffers.strings.values()
    return result


def _crashed(system: System, buffers: RecordBuffers, rows: int, exit_code: int | None) -> RunResult:
    code = exit_code or 0
    try:
        how = f"signal {signal.Signals(-code).name}" if code < 0 else f"exit code {code}"
    except ValueError:
        how = f"signal {-code}"
    component, t = int(buffers.where[0]), float(buffers.where[1])
    if component >= 0:
        name = system.components[component].name
        where = (f"{name} ({system.components[component].fmu.path.name}) crashed with {how} in "
                 f"fmi2Set*/fmi2DoStep/fmi2Get* at t = {t:.6g} s")
    else:
        where, t = f"an FMU crashed with {how} during set-up (instantiation or initialization)", \
            system.config.experiment.start
    kept = f"; the series is kept up to t = {buffers.record_time[rows - 1]:.6g} s" if rows else ""
    return RunResult(columns=[s.name for s in system.recorded], time=buffers.record_time[:rows].copy(),
                     values=buffers.record[:rows, : len(system.recorded)].copy(), status="failed",
                     reason=where + kept, failure_time=t, types=[s.type for s in system.recorded],
                     strings=buffers.strings.values())
