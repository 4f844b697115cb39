"""Check that an FMU is valid and runs: unpacked by the same safe unpacker `cosim run` uses (an
archive it refuses is bad input, exit 2), its model description read and checked as for a run,
fmpy's schema and model-structure validation, then a real load with fmpy's FMU2Slave (which catches
a missing exported symbol that the XML check cannot), instantiate, initialize, ten steps, terminate."""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu as fmpy_validate_fmu

from orchestrator.errors import InputError
from orchestrator.fmu.archive import UnpackedFmu, extract_once
from orchestrator.fmu.callbacks import MessageLog

VALIDATION_STEPS = 10
VALIDATION_STEP_SIZE = 1e-3


def validate(path: Path) -> list[str]:
    """Every problem found in the FMU at `path`, each naming the FMU (and variable where it can).
    An archive the unpacker refuses (absolute or '..' members, links, encrypted, too large) raises
    InputError, as for `cosim run`; the unpacked files are removed at exit."""
    name = path.name
    if not path.is_file():
        return [f"{name}: file not found ({path})"]
    if not zipfile.is_zipfile(path):
        return [f"{name}: not an FMU (not a zip archive)"]
    fmu = UnpackedFmu(path.resolve(), extract_once(path.resolve(), f"validate-{path.stem}-"))
    try:
        fmu.description  # noqa: B018 (read and checked as for a run)
    except InputError as e:
        return [str(e)]
    problems = [f"{name}: {p}" for p in fmpy_validate_fmu(str(fmu.directory))]
    if problems:
        return problems
    return [f"{name}: {p}" for p in _run_ten_steps(fmu)]


def _run_ten_steps(fmu: UnpackedFmu) -> list[str]:
    description = fmu.description
    if description.coSimulation is None:
        return ["offers no Co-Simulation interface"]
    try:
        fmu.check_platform()
    except InputError as e:
        return [str(e)]
    log = MessageLog()
    slave = None
    instantiated = False
    try:
        slave = FMU2Slave(guid=description.guid, unzipDirectory=str(fmu.directory),
                          modelIdentifier=description.coSimulation.modelIdentifier,
                          instanceName="validate")
        slave.instantiate(callbacks=log.callbacks, loggingOn=bool(description.coSimulation.needsExecutionTool))
        instantiated = True
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        problems = _check_outputs(slave, description, "after initialization")
        time = 0.0
        for _ in range(VALIDATION_STEPS):
            slave.doStep(currentCommunicationPoint=time, communicationStepSize=VALIDATION_STEP_SIZE)
            time += VALIDATION_STEP_SIZE
        problems += _check_outputs(slave, description, f"after {VALIDATION_STEPS} steps")
        slave.terminate()
        return problems
    except Exception as e:  # fmpy raises plain Exceptions for load and call failures
        return [f"{e}: {log.last_error()}"]
    finally:
        if slave is not None:
            if instantiated:
                slave.freeInstance()
            else:
                slave.freeLibrary()


def _check_outputs(slave: FMU2Slave, description, when: str) -> list[str]:  # noqa: ANN001
    reals = [v for v in description.modelVariables if v.causality == "output" and v.type == "Real"]
    values = slave.getReal([v.valueReference for v in reals]) if reals else []
    return [f"output '{v.name}' is {value} {when}" for v, value in zip(reals, values) if not math.isfinite(value)]
