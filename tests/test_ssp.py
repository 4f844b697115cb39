"""SSP export and import: schema validity, round trip, a cross-check against fmpy's SSP simulator,
and refusal of bad packages."""

from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pandas as pd
import pytest
from fmpy.ssp.ssd import ParameterSet, read_ssd, read_ssv
from fmpy.ssp.simulation import simulate_ssp

from orchestrator.cli import main
from orchestrator.config.schema import parse_run_config, read_run_config
from orchestrator.errors import InputError
from orchestrator.master import Simulator
from orchestrator.ssp.model import SSC_NS, SSD_NS, SSV_NS
from orchestrator.ssp.package import export_ssp, read_ssp
from orchestrator.ssp.read import read_package
from orchestrator.ssp.write import ssd_xml, ssv_xml
from orchestrator.system import build_system

ROOT = Path(__file__).resolve().parents[1]
PASSIVE = ROOT / "configs" / "runs" / "passive_iso_f.yaml"


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


@pytest.fixture(scope="module")
def exported(fmus, tmp_path_factory) -> Path:  # noqa: ANN001
    """passive_iso_f.yaml as an SSP (the full 60 s experiment; runs shorten it with --set)."""
    return export_ssp(PASSIVE, tmp_path_factory.mktemp("ssp") / "passive.ssp")


def _rewrite(source: Path, target: Path, changes: dict[str, bytes | None]) -> Path:
    """A copy of the package with members replaced (bytes) or removed (None)."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for info in zin.infolist():
            if info.filename in changes:
                continue
            zout.writestr(info, zin.read(info.filename))
        for name, content in changes.items():
            if content is not None:
                zout.writestr(name, content)
    return target


def _ssd(path: Path) -> ET.Element:
    with zipfile.ZipFile(path) as zf:
        return ET.fromstring(zf.read("SystemStructure.ssd"))


# ---- the package -----------------------------------------------------------------------------


def test_export_validates_against_fmpy_schemas(exported: Path) -> None:
    ssd = read_ssd(str(exported), validate=True)  # raises on a schema violation
    assert ssd.version == "1.0"
    assert [(c.name, c.source) for c in ssd.system.elements] == [
        (name, f"resources/{name}.fmu") for name in ("body", "susp", "road", "tire")]
    assert len(ssd.system.connections) == 132  # 22 wheel connections x 6
    binding = ssd.system.parameterBindings[0]
    assert binding.source == "resources/parameters.ssv"
    parameters = read_ssv(str(exported), "resources/parameters.ssv", validate=True)
    values = {p.name: (p.type, p.value) for p in parameters.parameters}
    assert values == {
        "body.speed": ("Real", "1.6667"),
        "road.mode": ("String", "iso8608"), "road.iso_class": ("String", "F"),
        "road.fade_in_start": ("Real", "0.0"), "road.fade_in_length": ("Real", "5.0"),
        "road.seed": ("Integer", "1"),  # from the config's `seed: 1`
        # bound values, resolved when the system was built (bindings: in xt28.yaml)
        "body.tire_k_static": ("Real", "1597437.0"), "body.tire_r0": ("Real", "0.72486"),
        "body.rolling_resistance": ("Real", "0.05"), "body.rolling_speed": ("Real", "0.05"),
        "road.track_width": ("Real", "2.35"),
        "susp.arm_length": ("Real", "1.008"), "susp.arm_eye_distance": ("Real", "1.2098"),
        "susp.arm_mount_distance": ("Real", "0.4794"), "susp.arm_mount_angle": ("Real", "0.9271188987"),
        "susp.arm_mean_angle": ("Real", "-0.1069886831472524"),
    }
    # every connection joins declared connectors, outputs to inputs
    kinds = {(c.name, k.name): k.kind for c in ssd.system.elements for k in c.connectors}
    for connection in ssd.system.connections:
        assert kinds[(connection.startElement, connection.startConnector)] == "output"
        assert kinds[(connection.endElement, connection.endConnector)] == "input"
    # units: each Real connector's unit is defined in ssd:Units
    root = _ssd(exported)
    defined = {u.get("name") for u in root.iter(_q(SSC_NS, "Unit"))}
    used = {r.get("unit") for r in root.iter(_q(SSC_NS, "Real")) if r.get("unit")}
    assert used and used <= defined
    experiment = root.find(_q(SSD_NS, "DefaultExperiment"))
    assert (experiment.get("startTime"), experiment.get("stopTime")) == ("0.0", "60.0")
    with zipfile.ZipFile(exported) as zf:
        assert zf.read("resources/road.fmu") == (ROOT / "fmus" / "road.fmu").read_bytes()


def test_export_is_atomic_and_reproducible(exported: Path, tmp_path: Path) -> None:
    again = export_ssp(PASSIVE, tmp_path / "again.ssp")
    assert hashlib.sha256(again.read_bytes()).digest() == hashlib.sha256(exported.read_bytes()).digest()
    assert [p.name for p in tmp_path.iterdir()] == ["again.ssp"]  # no temporary file left
    with pytest.raises(InputError):
        export_ssp(PASSIVE, tmp_path / "bad.ssp", ["components.susp.parameters.k_fornt=1"])
    assert [p.name for p in tmp_path.iterdir()] == ["again.ssp"]


def test_the_object_model_reads_and_writes_the_same_bytes(exported: Path) -> None:
    """Reader and writer are inverse on an exported package: SSD -> objects -> SSD is exact."""
    package = read_package(exported.resolve())
    ssd = package.ssd
    assert [c.name for c in ssd.system.elements] == ["body", "susp", "road", "tire"]
    assert len(ssd.system.connections) == 132 and ssd.default_experiment.stop == 60.0
    (binding,) = ssd.system.parameter_bindings
    assert binding.source == "resources/parameters.ssv"
    assert [a.type for a in ssd.all_annotations()] == ["com.opensimulationplatform", "org.forestry-cosim.experiment"]
    assert ssd.master_step_size == 1e-3  # from the OSP annotation, as libcosim reads it
    assert not package.notices.lines()  # nothing of our own package is ignored
    with zipfile.ZipFile(exported) as zf:
        assert ssd_xml(ssd) == zf.read("SystemStructure.ssd")
        assert ssv_xml(binding.parameter_set) == zf.read("resources/parameters.ssv")


def test_a_system_without_connections_is_valid_ssp(fmus, tmp_path: Path) -> None:  # noqa: ANN001
    """No empty ssd:Connections (the schema wants at least one ssd:Connection inside)."""
    config = tmp_path / "lone.yaml"
    config.write_text(f"""description: one road, nothing connected
components:
  road: {{fmu: {fmus["road"]}, parameters: {{mode: iso8608}}}}
connections: []
experiment: {{start: 0.0, stop: 0.1, step: 0.001}}
record: {{signals: ["road.*"]}}
metrics: {{enabled: false}}
""")
    package = export_ssp(config, tmp_path / "lone.ssp")
    ssd = read_ssd(str(package), validate=True)
    assert ssd.system.connections == []
    config_from_ssp, _ = read_ssp(package)
    assert list(config_from_ssp.components) == ["road"] and config_from_ssp.connections == []


def test_round_trip(exported: Path) -> None:
    overrides = ["experiment.stop=1.0"]
    yaml_config, yaml_loaded = read_run_config(str(PASSIVE), overrides)
    ssp_config, ssp_loaded = read_ssp(exported, overrides)
    assert ssp_config.experiment == yaml_config.experiment
    assert ssp_config.record == yaml_config.record
    assert ssp_config.metrics == yaml_config.metrics
    assert ssp_config.seed == yaml_config.seed == 1
    assert ssp_config.description == yaml_config.description
    assert list(ssp_config.components) == list(yaml_config.components)
    a, b = build_system(yaml_config, yaml_loaded), build_system(ssp_config, ssp_loaded)
    for x, y in zip(a.components, b.components):
        assert x.name == y.name
        assert x.fmu.path.read_bytes() == y.fmu.path.read_bytes()
        assert x.parameters == y.parameters
        assert {k: type(v) for k, v in x.parameters.items()} == {k: type(v) for k, v in y.parameters.items()}
    assert a.links == b.links
    assert a.order == b.order
    assert a.recorded == b.recorded
    # --set seed works on the package as on the YAML file: the seed is given by `seed` again
    reseeded, loaded = read_ssp(exported, ["seed=7"])
    reseeded_system = build_system(reseeded, loaded)
    assert reseeded_system.components[reseeded_system.index("road")].parameters["seed"] == 7


def test_cli_run_of_the_ssp_equals_the_yaml_run(exported: Path, tmp_path: Path) -> None:
    package = tmp_path / "cli.ssp"
    assert main(["export-ssp", str(PASSIVE), str(package)]) == 0
    short = ["--set", "experiment.stop=1.0", "--set", "metrics.enabled=false"]  # too short for ISO weighting
    assert main(["run", str(package), "--out", str(tmp_path / "ssp"), *short]) == 0
    assert main(["run", str(PASSIVE), "--out", str(tmp_path / "yaml"), *short]) == 0
    from_ssp = pd.read_parquet(tmp_path / "ssp" / "timeseries.parquet")
    from_yaml = pd.read_parquet(tmp_path / "yaml" / "timeseries.parquet")
    assert len(from_yaml) == 1001 and from_yaml.shape[1] == 40
    pd.testing.assert_frame_equal(from_ssp, from_yaml, check_exact=True)


def test_string_parameter_files_travel_in_the_package(fmus, tmp_path: Path) -> None:  # noqa: ANN001
    track = ROOT / "fmu_src" / "road" / "resources" / "skogforsk_track_estimate.csv"
    package = export_ssp(PASSIVE, tmp_path / "track.ssp", [
        "components.road.parameters.mode=track", f"components.road.parameters.track_file={track}"])
    parameters = read_ssv(str(package), "resources/parameters.ssv")
    member = next(p.value for p in parameters.parameters if p.name == "road.track_file")
    assert member == "resources/files/road.track_file/skogforsk_track_estimate.csv"
    config, _ = read_ssp(package)
    extracted = Path(config.components["road"].parameters["track_file"])
    assert extracted.is_absolute() and extracted.read_bytes() == track.read_bytes()


def test_an_ssp_made_elsewhere(exported: Path, tmp_path: Path) -> None:
    """No annotation of ours, inline component-level bindings with a prefix, a fixed-step master."""
    root = _ssd(exported)
    root.remove(root.find(_q(SSD_NS, "DefaultExperiment")))
    ET.SubElement(root, _q(SSD_NS, "DefaultExperiment"), {"stopTime": "0.1"})
    system = root.find(_q(SSD_NS, "System"))
    system.remove(system.find(_q(SSD_NS, "ParameterBindings")))
    for component in system.iter(_q(SSD_NS, "Component")):
        for bindings in component.findall(_q(SSD_NS, "ParameterBindings")):
            component.remove(bindings)
    annotations = ET.SubElement(system, _q(SSD_NS, "Annotations"))
    annotation = ET.SubElement(annotations, _q(SSC_NS, "Annotation"), {"type": "com.example.master"})
    ET.SubElement(annotation, "{urn:example}FixedStepMaster", {"stepSize": "0.002"})
    road = next(c for c in system.iter(_q(SSD_NS, "Component")) if c.get("name") == "road")
    connectors = road.find(_q(SSD_NS, "Connectors"))
    bindings = ET.Element(_q(SSD_NS, "ParameterBindings"))
    road.insert(list(road).index(connectors) + 1, bindings)
    binding = ET.SubElement(bindings, _q(SSD_NS, "ParameterBinding"), {"prefix": "fade_"})
    values = ET.SubElement(binding, _q(SSD_NS, "ParameterValues"))
    parameter_set = ET.SubElement(values, _q(SSV_NS, "ParameterSet"), {"version": "1.0", "name": "p"})
    parameter = ET.SubElement(ET.SubElement(parameter_set, _q(SSV_NS, "Parameters")), _q(SSV_NS, "Parameter"),
                              {"name": "in_length"})
    ET.SubElement(parameter, _q(SSV_NS, "Real"), {"value": "2.5"})
    package = _rewrite(exported, tmp_path / "elsewhere.ssp", {
        "SystemStructure.ssd": ET.tostring(root, encoding="UTF-8", xml_declaration=True)})
    read_ssd(str(package), validate=True)
    config, loaded = read_ssp(package)
    assert config.experiment.step == 0.002 and config.experiment.stop == 0.1
    assert config.experiment.master == "gauss-seidel" and config.seed is None
    assert config.components["road"].parameters == {"fade_in_length": 2.5}
    connected = {c.source for c in config.connections}
    assert set(config.record.signals) == connected
    system_ = build_system(config, loaded)
    assert {s.name for s in system_.recorded} == connected
    with Simulator(system_) as simulator:
        assert simulator.run().ok


# ---- cross-check against fmpy's SSP simulator ---------------------------------------------------


def test_cross_check_against_fmpy_simulate_ssp(exported: Path) -> None:
    """fmpy's Jacobi master (connections start at 0.0, row t = outputs after the step t -> t+h) and
    ours in cross_check mode, both applying the same Real/Integer parameter set."""
    stop, step = 0.5, 1e-3
    everything = read_ssv(str(exported), "resources/parameters.ssv")
    # fmpy cannot set String parameters and sets every Boolean to True: hand it Real/Integer only
    numeric = [p for p in everything.parameters if p.type in ("Real", "Integer")]
    assert any(p.type == "String" for p in everything.parameters)  # road.mode, iso_class: FMU defaults
    theirs = simulate_ssp(str(exported), start_time=0.0, stop_time=stop, step_size=step,
                          parameter_set=ParameterSet(name="numeric", parameters=numeric))

    config, loaded = read_ssp(exported, [f"experiment.stop={stop}", "experiment.master=jacobi",
                                         "experiment.cross_check=true"])
    kept = {tuple(p.name.split(".", 1)) for p in numeric}
    for name, component in loaded.data["components"].items():
        component["parameters"] = {k: v for k, v in component["parameters"].items() if (name, k) in kept}
    connected = list(dict.fromkeys(c["from"] for c in loaded.data["connections"]))
    loaded.data["record"]["signals"] = connected
    config = parse_run_config(loaded)
    system = build_system(config, loaded)
    applied = {(c.name, k) for c in system.components for k in c.parameters}
    assert applied == kept  # the very same parameter set (road.seed comes back through `seed`)
    with Simulator(system) as simulator:
        ours = simulator.run()
    assert ours.ok, ours.reason
    assert len(theirs) == len(ours.time) - 1 == 500
    np.testing.assert_allclose(theirs["time"] + step, ours.time[1:], rtol=0, atol=1e-12)
    worst = 0.0
    for name in connected:
        a, b = ours.signal(name)[1:], theirs[name]
        floor = 1e-9 * max(float(np.max(np.abs(b))), 1e-300)
        relative = np.abs(a - b) / np.maximum(np.abs(b), floor)
        worst = max(worst, float(relative.max()))
    print(f"max relative difference vs fmpy over {len(connected)} signals: {worst:.3g}")
    assert worst <= 1e-9
    # fmpy's start is violent: the tire sees the hub at z = 0 on its first step
    assert theirs["tire.tire_fz_fl"][0] > 10 * float(np.median(theirs["tire.tire_fz_fl"]))


# ---- bad packages ------------------------------------------------------------------------------


@pytest.mark.parametrize("member", ["../evil", "/abs/evil"])
def test_members_leaving_the_package_are_refused(exported: Path, tmp_path: Path, member: str) -> None:
    package = tmp_path / "evil.ssp"
    with zipfile.ZipFile(exported) as zin, zipfile.ZipFile(package, "w") as zout:
        for info in zin.infolist():
            zout.writestr(info, zin.read(info.filename))
        zout.writestr(zipfile.ZipInfo(member), b"owned")
    assert zipfile.ZipFile(package).namelist()[-1] == member
    with pytest.raises(InputError, match=f"'{member}'"):
        read_ssp(package)
    assert not (tmp_path / "evil").exists()
    assert main(["run", str(package), "--out", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out").exists()


def test_connection_to_an_unknown_component(exported: Path, tmp_path: Path) -> None:
    root = _ssd(exported)
    connection = next(root.iter(_q(SSD_NS, "Connection")))
    connection.set("endElement", "raod")
    package = _rewrite(exported, tmp_path / "unknown.ssp", {
        "SystemStructure.ssd": ET.tostring(root, encoding="UTF-8", xml_declaration=True)})
    with pytest.raises(InputError, match=r"unknown\.ssp.*endElement 'raod'.*did you mean 'road'"):
        read_ssp(package)


def test_nested_systems_are_refused(exported: Path, tmp_path: Path) -> None:
    root = _ssd(exported)
    elements = root.find(f"{_q(SSD_NS, 'System')}/{_q(SSD_NS, 'Elements')}")
    ET.SubElement(elements, _q(SSD_NS, "System"), {"name": "trailer"})
    package = _rewrite(exported, tmp_path / "nested.ssp", {
        "SystemStructure.ssd": ET.tostring(root, encoding="UTF-8", xml_declaration=True)})
    with pytest.raises(InputError, match="nested system 'trailer'"):
        read_ssp(package)


@pytest.mark.parametrize("content, message", [
    (None, "has no SystemStructure.ssd"),
    (b"<ssd:SystemStructureDescription", "SystemStructure.ssd is not readable XML"),
    (b"<a/>", "expected ssd:SystemStructureDescription"),
])
def test_broken_ssd(exported: Path, tmp_path: Path, content: bytes | None, message: str) -> None:
    package = _rewrite(exported, tmp_path / "broken.ssp", {"SystemStructure.ssd": content})
    with pytest.raises(InputError, match=f"broken.ssp.*{message}"):
        read_ssp(package)


def test_bad_input_exit_codes(tmp_path: Path) -> None:
    assert main(["export-ssp", str(tmp_path / "missing.yaml"), str(tmp_path / "x.ssp")]) == 2
    (tmp_path / "not.ssp").write_bytes(b"not a zip")
    assert main(["run", str(tmp_path / "not.ssp"), "--out", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "x.ssp").exists() and not (tmp_path / "out").exists()


def test_every_experiment_and_record_setting_travels_in_the_package(fmus, tmp_path: Path) -> None:  # noqa: ANN001
    """What SSP 1.0 has no place for (tearing, loop iteration, record.csv, ...) rides in cosim's
    annotation: the package's run configuration equals the YAML file's, setting by setting."""
    from tests.fixture_paths import FIXTURE_CONFIGS

    overrides = ["experiment.tear=[b.n_in]", "experiment.algebraic_loops=iterate", "experiment.loop_iterations=7",
                 "experiment.loop_tolerance=1e-6", "experiment.init_tolerance=1e-9", "record.csv=true",
                 "record.decimation=2", "experiment.limits={a.x: [-1, 9]}"]
    config = FIXTURE_CONFIGS / "type_probe.yaml"
    ssp = tmp_path / "settings.ssp"
    assert main(["export-ssp", str(config), str(ssp), *[a for o in overrides for a in ("--set", o)]]) == 0
    yaml_config, _ = read_run_config(str(config), overrides)
    ssp_config, _ = read_ssp(ssp)
    assert ssp_config.experiment == yaml_config.experiment and ssp_config.record == yaml_config.record
    assert ssp_config.experiment.tear == ["b.n_in"] and ssp_config.record.csv
