"""SSP as other tools write and read it: our exported package run in ecospy 0.7.2 and libcosimpy 0.0.6
against our Jacobi master, the per-component parameter bindings they apply, unpacked folders and
bare .ssd files, SSP prefixes without their namespace declaration, the OSP step annotation, and the
annotations that are refused."""

from __future__ import annotations

import ctypes
import re
import shutil
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from orchestrator.cli import main
from orchestrator.master import Simulator
from orchestrator.ssp.model import SSC_NS, SSD_NS
from orchestrator.ssp.package import export_ssp, read_ssp
from orchestrator.ssp.model import OSP_NS
from orchestrator.system import build_system
from tests.fixture_paths import FIXTURE_CONFIGS

QUARTER_CAR = FIXTURE_CONFIGS / "quarter_car.yaml"
STOP, STEP = 1.0, 1e-3
# Not the FMUs' defaults, so that a tool that skips the bindings runs another system: the body's
# speed (FMU default 1.6667 m/s) and the road's String parameters (default class F).
OVERRIDES = [f"experiment.stop={STOP}", "components.road.parameters.mode=iso8608",
             "components.road.parameters.iso_class=E"]
# The tools and our master pass the same doubles through the same FMU binaries; what differs is the
# order of a few floating-point operations at initialization. Measured: at most 1.1e-14 of each
# signal's largest magnitude over 1 s; a parameter left at its default changes them by 1e-2 to 1.
AGREEMENT = 1e-12


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


@pytest.fixture(scope="module")
def package(fmus, tmp_path_factory) -> Path:  # noqa: ANN001
    return export_ssp(QUARTER_CAR, tmp_path_factory.mktemp("interop") / "quarter_car.ssp", OVERRIDES)


@pytest.fixture(scope="module")
def ours(package: Path) -> tuple[list[str], np.ndarray]:
    """Our Jacobi master on the package: the recorded signals, row k after k steps (row 0: the start)."""
    config, loaded = read_ssp(package, ["experiment.master=jacobi"])
    system = build_system(config, loaded)
    with Simulator(system) as simulator:
        result = simulator.run()
    assert result.ok, result.reason
    signals = [signal.name for signal in system.recorded]
    return signals, np.column_stack([result.signal(name) for name in signals])


def _ssd(path: Path) -> ET.Element:
    with zipfile.ZipFile(path) as zf:
        return ET.fromstring(zf.read("SystemStructure.ssd"))


def _with_ssd(source: Path, target: Path, ssd: bytes) -> Path:
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info, ssd if info.filename == "SystemStructure.ssd" else zin.read(info.filename))
    return target


def _without_component_bindings(package: Path, target: Path) -> Path:
    root = _ssd(package)
    for component in root.iter(_q(SSD_NS, "Component")):
        for bindings in component.findall(_q(SSD_NS, "ParameterBindings")):
            component.remove(bindings)
    return _with_ssd(package, target, ET.tostring(root, encoding="UTF-8", xml_declaration=True))


def _ecospy(package: Path, signals: list[str]) -> np.ndarray:
    """ecospy's master, row k after k steps; the parameter set is chosen by name (all of our
    components' sets are named "parameters")."""
    tbb = Path(sys.prefix) / "lib" / "libtbb.so.12"  # ecospy's library needs oneTBB (the `tbb` wheel)
    if tbb.is_file():
        ctypes.CDLL(str(tbb), mode=ctypes.RTLD_GLOBAL)
    from ecospy import EcosSimulation

    identifiers = [name.replace(".", "::", 1) for name in signals]
    simulation = EcosSimulation(ssp_path=str(package), step_size=STEP)
    try:
        simulation.init(parameter_set="parameters")
        rows = [[simulation.get_real(i) for i in identifiers]]
        for _ in range(round(STOP / STEP)):
            simulation.step()
            rows.append([simulation.get_real(i) for i in identifiers])
        simulation.terminate()
    finally:
        simulation.free()
    return np.array(rows)


def _libcosim(package: Path, signals: list[str]) -> np.ndarray:
    """libcosim's master with the step of the package's OSP annotation, row k after k + 1 steps."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(package))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    references = []
    for name in signals:
        component, variable = name.split(".", 1)
        index = execution.slave_index_from_instance_name(component)
        references.append((index, next(v.reference for v in execution.slave_variables(index)
                                       if v.name.decode() == variable)))
    rows = []
    for _ in range(round(STOP / STEP)):
        assert execution.step()
        rows.append([observer.last_real_values(index, [reference])[0] for index, reference in references])
    return np.array(rows)


def _relative(theirs: np.ndarray, ours: np.ndarray) -> np.ndarray:
    """Per signal: the largest difference over the run, relative to the signal's largest magnitude."""
    return np.abs(theirs - ours).max(axis=0) / np.maximum(np.abs(ours).max(axis=0), 1e-300)


# ---- the real tools ------------------------------------------------------------------------------


def test_libcosim_runs_our_package_as_our_jacobi_master(package: Path, ours) -> None:  # noqa: ANN001
    signals, values = ours
    difference = _relative(_libcosim(package, signals), values[1:])
    print(f"libcosim vs our Jacobi master, largest relative difference: {difference.max():.3g}")
    assert difference.max() <= AGREEMENT, dict(zip(signals, difference))
    theirs = _libcosim(_without_component_bindings(package, package.with_name("bare.ssp")), signals)
    missed = _relative(theirs, values[1:])
    assert missed[signals.index("body.hub_x_fl")] > 0.5  # 1.6667 m/s instead of 6
    assert missed[signals.index("road.road_z_fl")] > 0.1  # class F instead of E: a String parameter


def test_ecospy_runs_our_package_as_our_jacobi_master(package: Path, ours) -> None:  # noqa: ANN001
    """ecospy reads an output after it has set the inputs of the next step, so a component whose
    outputs depend on its inputs (road, tire, suspension) shows one step ahead of ours; the body's
    outputs depend on its state only and line up."""
    signals, values = ours
    theirs = _ecospy(package, signals)
    state = [name.startswith("body.") for name in signals]
    difference = np.where(state, _relative(theirs[1:], values[1:]), _relative(theirs[:-1], values[1:]))
    print(f"ecospy vs our Jacobi master, largest relative difference: {difference.max():.3g}")
    assert difference.max() <= AGREEMENT, dict(zip(signals, difference))
    missed = _relative(_ecospy(_without_component_bindings(package, package.with_name("bare.ssp")), signals)[1:],
                       values[1:])
    assert missed[signals.index("body.hub_x_fl")] > 0.5
    assert missed[signals.index("road.road_z_fl")] > 0.1


# ---- what cosim run accepts ----------------------------------------------------------------------


def _series(folder: Path) -> pd.DataFrame:
    return pd.read_parquet(folder / "timeseries.parquet")


def test_an_unpacked_folder_and_a_bare_ssd_run_as_the_archive(package: Path, tmp_path: Path) -> None:
    short = ["--set", "experiment.stop=0.05"]
    assert main(["run", str(package), "--out", str(tmp_path / "archive"), *short]) == 0
    unpacked = tmp_path / "unpacked"
    with zipfile.ZipFile(package) as zf:
        zf.extractall(unpacked)
    assert main(["run", str(unpacked), "--out", str(tmp_path / "folder"), *short]) == 0
    # a bare .ssd of any name, its FMUs elsewhere: sources are relative to the .ssd's folder
    elsewhere = tmp_path / "models" / "system"
    elsewhere.mkdir(parents=True)
    shutil.move(unpacked / "resources", tmp_path / "models" / "resources")
    text = (unpacked / "SystemStructure.ssd").read_text().replace('source="resources/', 'source="../resources/')
    (elsewhere / "quarter.ssd").write_text(text)
    assert main(["run", str(elsewhere / "quarter.ssd"), "--out", str(tmp_path / "ssd"), *short]) == 0
    reference = _series(tmp_path / "archive")
    assert len(reference) == 51
    for name in ("folder", "ssd"):
        pd.testing.assert_frame_equal(_series(tmp_path / name), reference, check_exact=True)


def test_a_folder_without_an_ssd_is_refused(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    (tmp_path / "empty").mkdir()
    assert main(["run", str(tmp_path / "empty"), "--out", str(tmp_path / "out")]) == 2
    assert "a folder without SystemStructure.ssd" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


# ---- lenient where other tools are ---------------------------------------------------------------


def test_prefixes_without_namespace_declarations(package: Path, tmp_path: Path, capsys) -> None:  # noqa: ANN001
    """libcosim and ecospy match the prefixes ssd:, ssc:, ssv:, not namespaces: an SSD and an .ssv
    without their xmlns declarations run there, and are read here, with one warning."""
    unpacked = tmp_path / "unpacked"
    with zipfile.ZipFile(package) as zf:
        zf.extractall(unpacked)
    for member in ("SystemStructure.ssd", "resources/parameters.ssv"):
        file = unpacked / member
        file.write_text(re.sub(r' xmlns:(ssd|ssc|ssv|osp)="[^"]*"', "", file.read_text()))
    assert "xmlns:ssv" not in (unpacked / "resources/parameters.ssv").read_text()
    lenient, _ = read_ssp(unpacked)
    strict, _ = read_ssp(package)
    assert lenient.model_dump(exclude={"components"}) == strict.model_dump(exclude={"components"})
    def parameters(config) -> dict:  # noqa: ANN001 (a file's path is where its package was unpacked)
        return {(k, name): Path(value).name if name.endswith("_file") else value
                for k, c in config.components.items() for name, value in c.parameters.items()}

    assert parameters(lenient) == parameters(strict) and len(parameters(strict)) == 7
    warnings = [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1, warnings
    assert "SystemStructure.ssd" in warnings[0] and "without their xmlns declaration" in warnings[0]
    assert "(and 1 more like it)" in warnings[0]  # the .ssv


def _made_elsewhere(package: Path, tmp_path: Path, annotate) -> Path:  # noqa: ANN001
    """The package without our annotation, the DefaultExperiment's annotations made by `annotate`."""
    ET.register_namespace("osp", OSP_NS)
    root = _ssd(package)
    experiment = root.find(_q(SSD_NS, "DefaultExperiment"))
    experiment.remove(experiment.find(_q(SSD_NS, "Annotations")))
    annotate(root, ET.SubElement(experiment, _q(SSD_NS, "Annotations")))
    return _with_ssd(package, tmp_path / "elsewhere.ssp", ET.tostring(root, encoding="UTF-8", xml_declaration=True))


def _osp(annotations: ET.Element, algorithm: str, **attributes: str) -> None:
    annotation = ET.SubElement(annotations, _q(SSC_NS, "Annotation"), {"type": "com.opensimulationplatform"})
    ET.SubElement(ET.SubElement(annotation, _q(OSP_NS, "Algorithm")), _q(OSP_NS, algorithm), attributes)


def test_the_osp_step_annotation_sets_the_step(package: Path, tmp_path: Path, capsys) -> None:  # noqa: ANN001
    def annotate(root: ET.Element, annotations: ET.Element) -> None:
        _osp(annotations, "FixedStepAlgorithm", baseStepSize="0.002", numWorkerThreads="4")
        for k in range(2):  # a tool's drawing settings: ignored, one warning for the type
            other = ET.SubElement(annotations, _q(SSC_NS, "Annotation"), {"type": "com.example.gui"})
            ET.SubElement(other, "{urn:example}Window", {"width": str(640 + k)})

    config, _ = read_ssp(_made_elsewhere(package, tmp_path, annotate))
    assert config.experiment.step == 0.002 and config.experiment.master == "gauss-seidel"
    warnings = [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 2, warnings
    assert 'numWorkerThreads="4" ignored' in warnings[0]
    assert "'com.example.gui'" in warnings[1] and "(and 1 more like it)" in warnings[1]


# ---- refused: annotations that would change the system -------------------------------------------


def _ecco(root: ET.Element, annotations: ET.Element) -> None:
    _osp(annotations, "EccoAlgorithm", stepSize="0.001")


def _variable_step(root: ET.Element, annotations: ET.Element) -> None:
    annotation = ET.SubElement(annotations, _q(SSC_NS, "Annotation"), {"type": "org.openmodelica"})
    ET.SubElement(ET.SubElement(annotation, "{https://openmodelica.org/oms}SimulationInformation"),
                  "{https://openmodelica.org/oms}VariableStepMaster", {"initialStepSize": "1e-4"})


def _own_rate(root: ET.Element, annotations: ET.Element) -> None:
    _osp(annotations, "FixedStepAlgorithm", baseStepSize="0.001")
    body = next(c for c in root.iter(_q(SSD_NS, "Component")) if c.get("name") == "body")
    hint = ET.SubElement(ET.SubElement(body, _q(SSD_NS, "Annotations")), _q(SSC_NS, "Annotation"),
                         {"type": "com.opensimulationplatform"})
    ET.SubElement(hint, _q(OSP_NS, "StepSizeHint"), {"value": "0.004"})


def _two_steps(root: ET.Element, annotations: ET.Element) -> None:
    _osp(annotations, "FixedStepAlgorithm", baseStepSize="0.001")
    annotation = ET.SubElement(annotations, _q(SSC_NS, "Annotation"), {"type": "org.openmodelica"})
    ET.SubElement(annotation, "{https://openmodelica.org/oms}FixedStepMaster", {"stepSize": "0.01"})


@pytest.mark.parametrize("annotate, says", [
    (_ecco, ["DefaultExperiment", "'com.opensimulationplatform'", "<osp:EccoAlgorithm>",
             "a co-simulation master cosim does not run"]),
    (_variable_step, ["'org.openmodelica'", "VariableStepMaster>", "a co-simulation master cosim does not run"]),
    (_own_rate, ["Component 'body'", 'osp:StepSizeHint value="0.004"', "the master's step (0.001 s)"]),
    (_two_steps, ["two master steps: 0.001 s", "0.01 s"]),
])
def test_annotations_that_change_the_system_are_refused(package: Path, tmp_path: Path, capsys,  # noqa: ANN001
                                                        annotate, says: list[str]) -> None:  # noqa: ANN001
    elsewhere = _made_elsewhere(package, tmp_path, annotate)
    assert main(["run", str(elsewhere), "--out", str(tmp_path / "out"), "--set", "experiment.stop=0.01"]) == 2
    error = capsys.readouterr().err
    assert "elsewhere.ssp: SystemStructure.ssd" in error and "Traceback" not in error
    for text in says:
        assert text in error, error
    assert not (tmp_path / "out").exists()
