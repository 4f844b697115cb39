"""`cosim validate`: every FMU is first opened as `cosim run` opens it (`fmu.archive.unpack`: the file,
the archive, FMI 2.0, one CoSimulation interface whose modelIdentifier names a binary for this
platform inside the FMU), and what is refused there is refused here with the same message and exit
2, before any FMU is loaded. Then, for each FMU, its model description is checked (a problem is a
FAIL line) and a short trial run is made in a child process with a time limit, so an FMU that
crashes, exits or hangs is a FAIL line naming it and what happened, and the next FMU is still
validated."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import TextIO

from orchestrator.errors import InputError
from orchestrator.fmu.archive import UnpackedFmu, unpack
from orchestrator.fmu.validate import description_problems, trial_run_problems
from orchestrator.master.isolated import call_isolated
from orchestrator.stop_signals import InterruptFlag, Interrupted


def validate_fmus(paths: list[str], timeout: float, stream: TextIO | None = None) -> int:
    """Validate the FMUs at `paths`, one `ok` or `FAIL` line each on `stream`, each trial run given
    `timeout` s of wall time (load, initialize, ten steps, terminate); the exit code: 0 if
    every FMU passed, 1 if one failed. InputError (exit 2) for an FMU `cosim run` would refuse, and
    `Interrupted` (after the FAIL line of the FMU it stopped) for Ctrl-C, SIGTERM or SIGHUP."""
    stream = stream or sys.stdout
    if not (math.isfinite(timeout) and timeout > 0):
        raise InputError(f"--timeout {timeout:g}: expected a finite number of seconds > 0")
    fmus = [unpack(Path(path)) for path in paths]
    failed = 0
    for index, fmu in enumerate(fmus):
        interrupt = InterruptFlag()
        problems = description_problems(fmu)  # Python only: a stop signal ends it as usual
        if not problems:
            with interrupt:
                problems = _trial_run(fmu, timeout, interrupt)
        failed += bool(problems)
        for problem in problems or [fmu.path.name]:
            print(f"{'FAIL' if problems else 'ok  '} {problem}", file=stream, flush=True)
        if interrupt.requested:
            left = len(fmus) - index - 1
            raise Interrupted(interrupt.signum, f"{left} more FMU{'s' * (left != 1)} not validated" if left else "")
    if failed:
        print(f"{failed} of {len(paths)} FMUs failed validation", file=stream)
    return 1 if failed else 0


def _trial_run(fmu: UnpackedFmu, timeout: float, interrupt: InterruptFlag) -> list[str]:
    """The trial run's problems, found in a child process; a crash, an exit, a hang past `timeout`
    s or a stop signal (`interrupt`) is one, naming the FMU, what happened and in which FMI call."""
    outcome = call_isolated(lambda say: trial_run_problems(fmu, say), timeout, lambda: interrupt.requested)
    if not outcome.ended:
        return outcome.value
    during = f" while {outcome.phase}" if outcome.phase else ""
    if outcome.ended == "interrupted":
        return [f"{fmu.path.name}: interrupted ({interrupt.description}){during}; not validated"]
    if outcome.ended.startswith("did not return"):
        return [f"{fmu.path.name}: {outcome.ended}{during} (it hangs, or needs more time: --timeout SECONDS)"]
    if outcome.ended.startswith("ended"):
        return [f"{fmu.path.name}: {outcome.ended}{during} (an FMU must return to the program that loaded "
                "it, not end it)"]
    return [f"{fmu.path.name}: {outcome.ended}{during}"]
