"""Check that an FMU is valid and runs, in two parts. `description_problems`: its model description
read and checked as for a run, then fmpy's schema and model-structure validation (Python only, no
FMU code). `trial_run_problems`: a real load with fmpy's FMU2Slave (which catches a missing exported
symbol that the XML check cannot), instantiate, initialize, ten steps (fewer if the FMU ends the
simulation as FMI allows: fmi2Discard and fmi2Terminated, which `cosim run` takes as a normal end),
reading its outputs of every type after initialization and at the end, terminate; this runs the
FMU's code, so `cosim validate` calls it in a child process (`master.isolated.call_isolated`).

What `cosim run` refuses before it loads an FMU (the file, the archive, FMI 2.0, the binary for
this platform) is refused before either part, by the same `archive.unpack`."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2Discard, fmi2Terminated
from fmpy.validation import validate_fmu as fmpy_validate_fmu

from orchestrator.errors import InputError
from orchestrator.fmu.archive import UnpackedFmu, unpack
from orchestrator.fmu.callbacks import MessageLog

VALIDATION_STEPS = 10
VALIDATION_STEP_SIZE = 1e-3  # s


def validate(path: Path) -> list[str]:
    """Every problem found in the FMU at `path`, found in this process (an FMU that crashes or exits
    takes the process with it; `cosim validate` makes the trial run in a child). InputError for what
    `cosim run` refuses before loading an FMU."""
    fmu = unpack(path)
    return description_problems(fmu) or trial_run_problems(fmu)


def description_problems(fmu: UnpackedFmu) -> list[str]:
    """What is wrong in the FMU's model description, each naming the FMU (and the variable or
    element where it can); [] when nothing is."""
    try:
        fmu.description  # noqa: B018 (read and checked as for a run)
    except InputError as e:
        return [str(e)]
    return [f"{fmu.path.name}: {p}" for p in fmpy_validate_fmu(str(fmu.directory))]


def trial_run_problems(fmu: UnpackedFmu, say: Callable[[str], None] = lambda phase: None) -> list[str]:
    """What goes wrong when the FMU is loaded and runs ten steps, each naming the FMU; [] when
    nothing does. `say(phase)` is told what is done next ('calling fmi2DoStep from t = 0.003 s')."""
    return [f"{fmu.path.name}: {p}" for p in _run_ten_steps(fmu, say)]


def _run_ten_steps(fmu: UnpackedFmu, say: Callable[[str], None]) -> list[str]:
    description = fmu.description
    log = MessageLog()
    slave = None
    instantiated = False
    try:
        say("loading its binary (the library's initializers run)")
        slave = FMU2Slave(guid=description.guid, unzipDirectory=str(fmu.directory),
                          modelIdentifier=fmu.model_identifier, instanceName="validate")
        say("calling fmi2Instantiate")
        slave.instantiate(callbacks=log.callbacks, loggingOn=bool(description.coSimulation.needsExecutionTool))
        instantiated = True
        say("initializing it (fmi2SetupExperiment, fmi2EnterInitializationMode, fmi2ExitInitializationMode)")
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        say("calling fmi2Get* on its outputs after initialization")
        problems = _check_outputs(slave, description, "after initialization")
        time, steps = 0.0, 0
        while steps < VALIDATION_STEPS:
            say(f"calling fmi2DoStep from t = {time:.6g} s")
            if not _step(slave, time, say):
                break  # the FMU ended the simulation: a normal end
            time += VALIDATION_STEP_SIZE
            steps += 1
        say(f"calling fmi2Get* on its outputs after {steps} steps")
        problems += _check_outputs(slave, description, f"after {steps} steps")
        say("calling fmi2Terminate")
        slave.terminate()
        return problems
    except Exception as e:  # fmpy raises plain Exceptions for load and call failures
        return [f"{e}: {log.last_error()}"]
    finally:
        if slave is not None:
            say("calling fmi2FreeInstance")
            if instantiated:
                slave.freeInstance()
            else:
                slave.freeLibrary()


def _step(slave: FMU2Slave, time: float, say: Callable[[str], None]) -> bool:
    """One step from `time` (s); False when the FMU answered fmi2Discard and reports fmi2Terminated
    (it ended the simulation); any other failure raises."""
    try:
        slave.doStep(currentCommunicationPoint=time, communicationStepSize=VALIDATION_STEP_SIZE)
        return True
    except FMICallException as e:
        if e.status != fmi2Discard:
            raise
        say(f"calling fmi2GetBooleanStatus(fmi2Terminated) after fmi2Discard from t = {time:.6g} s")
        try:
            ended = slave.getBooleanStatus(fmi2Terminated)
        except Exception:  # noqa: BLE001 (an FMU that cannot say has not ended the simulation)
            ended = False
        if not ended:
            raise
        return False


def _check_outputs(slave: FMU2Slave, description, when: str) -> list[str]:  # noqa: ANN001
    """Every output read with its type's fmi2Get* (as a run reads them); the Real ones must be finite."""
    outputs = [v for v in description.modelVariables if v.causality == "output"]
    reals = [v for v in outputs if v.type == "Real"]
    values = slave.getReal([v.valueReference for v in reals]) if reals else []
    for kind, get in (("Integer", slave.getInteger), ("Enumeration", slave.getInteger),
                      ("Boolean", slave.getBoolean), ("String", slave.getString)):
        references = [v.valueReference for v in outputs if v.type == kind]
        if references:
            get(references)
    return [f"output '{v.name}' is {value} {when}" for v, value in zip(reals, values) if not math.isfinite(value)]
