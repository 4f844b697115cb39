"""Connections that convert a Real value linearly (`factor`, `offset` in a run configuration; an SSP
ssc:LinearTransformation; an SSP connection between two units of one quantity): the input receives
factor * output + offset, in both masters and both algorithms, through the SSP writer and reader.

The type_probe fixture (tests/fixtures/fmu_src/type_probe): after k steps x = k / 2, and x_echo
equals x_in (direct feedthrough). Unit definitions: SI, as FMI 2.0 and SSP 1.0 state them (value in
base units = factor * value + offset; km/h: factor 1/3.6; degC: offset 273.15).
"""

from __future__ import annotations

import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from orchestrator.cli import main
from orchestrator.config.schema import read_run_config
from orchestrator.master import Simulator
from orchestrator.ssp.read import read_package
from orchestrator.system import build_system
from tests.fixture_paths import FIXTURE_CONFIGS, FIXTURE_FMUS

ROWS = np.arange(11)  # type_probe.yaml: h = 0.1 s, 10 steps; row j after j steps
FACTOR, OFFSET = 2.5, -1.0


def _config(tmp_path: Path, **connection) -> Path:
    """a.x -> b.x_in with `connection`'s extra keys; a and b type_probe FMUs."""
    config = yaml.safe_load((FIXTURE_CONFIGS / "type_probe.yaml").read_text())
    config["components"] = {name: {"fmu": str(FIXTURE_FMUS / "type_probe.fmu")} for name in "ab"}
    config["connections"] = [{"from": "a.x", "to": "b.x_in", **connection}]
    config["record"] = {"signals": ["a.x", "b.x_echo"]}
    path = tmp_path / "transformed.yaml"
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_both_masters_pass_factor_times_output_plus_offset(fmus, tmp_path, algorithm):
    path = _config(tmp_path, factor=FACTOR, offset=OFFSET)
    config, loaded = read_run_config(path, [f"experiment.master={algorithm}"])
    frames = []
    for master in ("native", "reference"):
        with Simulator(build_system(config, loaded)) as simulator:
            result = simulator.run(master=master)
        assert result.ok, result.reason
        frames.append(result.frame())
    pd.testing.assert_frame_equal(frames[0], frames[1], check_exact=True)
    read = ROWS if algorithm == "gauss-seidel" else np.maximum(ROWS - 1, 0)  # b after a (GS), or step start
    assert frames[0]["a.x"].tolist() == list(0.5 * ROWS)
    assert frames[0]["b.x_echo"].to_numpy() == pytest.approx(FACTOR * 0.5 * read + OFFSET, abs=1e-15)


def test_the_identity_passes_the_value_unchanged(fmus, tmp_path):
    config, loaded = read_run_config(_config(tmp_path, factor=1.0, offset=0.0))
    with Simulator(build_system(config, loaded)) as simulator:
        frame = simulator.run().frame()
    assert (frame["b.x_echo"].to_numpy() == 0.5 * ROWS).all()


@pytest.mark.parametrize("extra, message", [
    ({"factor": ".nan"}, "connections.0.factor"),
    ({"offset": ".inf"}, "connections.0.offset"),
    ({"factor": "abc"}, "connections.0.factor"),
])
def test_a_factor_or_offset_that_is_not_a_finite_number_is_refused(fmus, tmp_path, capsys, extra, message):
    path = _config(tmp_path)
    text = path.read_text().replace("to: b.x_in", "to: b.x_in\n  " + "".join(f"{k}: {v}" for k, v in extra.items()))
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert f"transformed.yaml: {message}" in error and "Traceback" not in error
    assert not (tmp_path / "out").exists()


def test_a_transformation_of_a_non_real_connection_is_refused(fmus, tmp_path, capsys):
    path = _config(tmp_path)
    config = yaml.safe_load(path.read_text())
    config["connections"] = [{"from": "a.count", "to": "b.n_in", "factor": 2.0}]
    path.write_text(yaml.safe_dump(config))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert "connections.0: a.count -> b.n_in: factor and offset convert Real values only; this connection " \
           "passes a Integer" in error
    assert not (tmp_path / "out").exists()


def test_the_ssp_writer_and_reader_carry_the_transformation(fmus, tmp_path):
    path = _config(tmp_path, factor=FACTOR, offset=OFFSET)
    ssp = tmp_path / "transformed.ssp"
    assert main(["export-ssp", str(path), str(ssp)]) == 0
    with zipfile.ZipFile(ssp) as archive:
        ssd = archive.read("SystemStructure.ssd").decode()
    assert re.search(r'<ssc:LinearTransformation factor="2.5" offset="-1.0"\s*/>', ssd)
    connection, = read_package(ssp).ssd.system.connections
    assert (connection.factor, connection.offset) == (FACTOR, OFFSET)
    assert main(["run", str(ssp), "--out", str(tmp_path / "ssp")]) == 0
    assert main(["run", str(path), "--out", str(tmp_path / "yaml")]) == 0
    ours = pd.read_parquet(tmp_path / "ssp" / "timeseries.parquet")
    assert (ours["b.x_echo"].to_numpy() == pd.read_parquet(tmp_path / "yaml" / "timeseries.parquet")["b.x_echo"]).all()


def _edited_ssp(tmp_path: Path, edit) -> Path:  # noqa: ANN001 (str -> str)
    """The exported a.x -> b.x_in system as an unpacked SSP folder whose SSD `edit` changed."""
    ssp = tmp_path / "plain.ssp"
    assert main(["export-ssp", str(_config(tmp_path)), str(ssp)]) == 0
    folder = tmp_path / "unpacked"
    with zipfile.ZipFile(ssp) as archive:
        archive.extractall(folder)
    ssd = folder / "SystemStructure.ssd"
    ssd.write_text(edit(ssd.read_text()))
    return folder


def _transform(factor: str, offset: str):  # noqa: ANN202
    return lambda ssd: re.sub(r'(<ssd:Connection [^>]*?)\s*/>',
                              rf'\1><ssc:LinearTransformation factor="{factor}" offset="{offset}"/></ssd:Connection>',
                              ssd)


def test_an_ssp_made_elsewhere_with_a_linear_transformation_runs_it(fmus, tmp_path):
    folder = _edited_ssp(tmp_path, _transform("-3", "0.25"))
    assert main(["run", str(folder), "--out", str(tmp_path / "out")]) == 0
    frame = pd.read_parquet(tmp_path / "out" / "timeseries.parquet")
    assert frame["b.x_echo"].to_numpy() == pytest.approx(-3 * 0.5 * ROWS + 0.25, abs=1e-15)


@pytest.mark.parametrize("factor, offset, shown", [
    ("abc", "0", 'factor="abc" is not a number'),
    ("1", "INF", 'offset="INF" is not a finite number'),
    ("NaN", "0", 'factor="NaN" is not a finite number'),
])
def test_a_linear_transformation_that_is_not_finite_is_refused(fmus, tmp_path, capsys, factor, offset, shown):
    folder = _edited_ssp(tmp_path, _transform(factor, offset))
    assert main(["run", str(folder), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert "a.x -> b.x_in: LinearTransformation" in error and shown in error
    assert not (tmp_path / "out").exists()


def test_a_map_transformation_is_refused_naming_it(fmus, tmp_path, capsys):
    folder = _edited_ssp(tmp_path, lambda ssd: re.sub(
        r'(<ssd:Connection [^>]*?)\s*/>', r'\1><ssc:MapTransformation><ssc:MapEntry source="1" target="2"/>'
        r'</ssc:MapTransformation></ssd:Connection>', ssd))
    assert main(["run", str(folder), "--out", str(tmp_path / "out")]) == 2
    assert "<ssc:MapTransformation> is not supported" in capsys.readouterr().err


UNITS = """<ssd:Units>
<ssc:Unit name="km/h"><ssc:BaseUnit m="1" s="-1" factor="0.2777777777777778"/></ssc:Unit>
<ssc:Unit name="m/s"><ssc:BaseUnit m="1" s="-1"/></ssc:Unit>
<ssc:Unit name="degC"><ssc:BaseUnit K="1" offset="273.15"/></ssc:Unit>
<ssc:Unit name="K"><ssc:BaseUnit K="1"/></ssc:Unit>
<ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
</ssd:Units>"""


def _bare_ssd(tmp_path: Path, start_unit: str, end_unit: str, transformation: str = "") -> Path:
    """A bare .ssd joining two components' Real connectors of the given units (read, not run: the
    reader decides the conversion before any FMU is opened)."""
    connectors = {"a": f'<ssd:Connector name="v" kind="output"><ssc:Real unit="{start_unit}"/></ssd:Connector>',
                  "b": f'<ssd:Connector name="v" kind="input"><ssc:Real unit="{end_unit}"/></ssd:Connector>'}
    components = "".join(f'<ssd:Component name="{n}" source="resources/{n}.fmu"><ssd:Connectors>{c}</ssd:Connectors>'
                         "</ssd:Component>" for n, c in connectors.items())
    (tmp_path / "resources").mkdir(exist_ok=True)
    for name in connectors:
        shutil.copy(FIXTURE_FMUS / "type_probe.fmu", tmp_path / "resources" / f"{name}.fmu")
    path = tmp_path / "units.ssd"
    path.write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription version="1.0" name="units" '
        'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">'
        f'<ssd:System name="s"><ssd:Elements>{components}</ssd:Elements><ssd:Connections>'
        f'<ssd:Connection startElement="a" startConnector="v" endElement="b" endConnector="v">{transformation}'
        f"</ssd:Connection></ssd:Connections></ssd:System>{UNITS}</ssd:SystemStructureDescription>")
    return path


@pytest.mark.parametrize("start, end, factor, offset", [
    ("km/h", "m/s", 1 / 3.6, 0.0),
    ("m/s", "km/h", 3.6, 0.0),
    ("degC", "K", 1.0, 273.15),
    ("K", "degC", 1.0, -273.15),
    ("m/s", "m/s", 1.0, 0.0),
])
def test_an_ssp_connection_between_units_of_one_quantity_converts_by_their_definitions(fmus, tmp_path, start, end,
                                                                                       factor, offset):
    connection, = read_package(_bare_ssd(tmp_path, start, end)).ssd.system.connections
    assert connection.factor == pytest.approx(factor, rel=1e-15)
    assert connection.offset == pytest.approx(offset, rel=1e-15)


def test_a_linear_transformation_is_the_whole_conversion_between_units(fmus, tmp_path):
    path = _bare_ssd(tmp_path, "km/h", "m/s", '<ssc:LinearTransformation factor="0.5"/>')
    connection, = read_package(path).ssd.system.connections
    assert (connection.factor, connection.offset) == (0.5, 0.0)


def test_an_ssp_connection_between_different_quantities_is_refused(fmus, tmp_path, capsys):
    path = _bare_ssd(tmp_path, "m", "m/s")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert "units.ssd: Connection 0: a.v [m] -> b.v [m/s]: the units measure different quantities" in error
    assert not (tmp_path / "out").exists()
