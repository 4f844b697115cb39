"""Check that an FMU is valid and runs: fmpy's schema and model-structure validation, then a real
load with fmpy's FMU2Slave (which catches a missing exported symbol that the XML check cannot),
instantiate, initialize, ten steps, terminate."""

from __future__ import annotations

import math
import shutil
import tempfile
import zipfile
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu as fmpy_validate_fmu

from orchestrator.fmu.callbacks import MessageLog

VALIDATION_STEPS = 10
VALIDATION_STEP_SIZE = 1e-3


def validate(path: Path) -> list[str]:
    """Every problem found in the FMU at `path`, each naming the FMU (and variable where it can)."""
    name = path.name
    if not path.is_file():
        return [f"{name}: file not found ({path})"]
    if not zipfile.is_zipfile(path):
        return [f"{name}: not an FMU (not a zip archive)"]
    problems = [f"{name}: {p}" for p in fmpy_validate_fmu(str(path))]
    if problems:
        return problems
    return [f"{name}: {p}" for p in _run_ten_steps(path)]


def _run_ten_steps(path: Path) -> list[str]:
    description = read_model_description(str(path))
    if description.coSimulation is None:
        return ["offers no Co-Simulation interface"]
    unzip_dir = extract(str(path), unzipdir=tempfile.mkdtemp(prefix="cosim-validate-"))
    log = MessageLog()
    slave = None
    instantiated = False
    try:
        slave = FMU2Slave(guid=description.guid, unzipDirectory=unzip_dir,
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
        shutil.rmtree(unzip_dir, ignore_errors=True)


def _check_outputs(slave: FMU2Slave, description, when: str) -> list[str]:  # noqa: ANN001
    reals = [v for v in description.modelVariables if v.causality == "output" and v.type == "Real"]
    values = slave.getReal([v.valueReference for v in reals]) if reals else []
    return [f"output '{v.name}' is {value} {when}" for v, value in zip(reals, values) if not math.isfinite(value)]
