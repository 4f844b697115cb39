"""Input and output files: a CSV time series drives FMU inputs (`inputs: {file: ...}`, fmpy's layout
and convention), checked before any FMU is loaded; the series can also be written as CSV
(`record.csv: true`). The end_probe fixture FMU echoes its inputs: y = u (continuous, interpolated
linearly) and z = w (discrete, held). The comparison with fmpy.simulate_fmu on the same input is in
tests/test_termination.py."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from fmpy import simulate_fmu

from orchestrator.cli import main
from tests.fixture_paths import FIXTURE_CONFIGS, FIXTURE_FMUS

PROBE = str(FIXTURE_CONFIGS / "end_probe.yaml")  # probe: end_probe.fmu, h = 0.01 s, ends at 0.25 s


def run(tmp_path, csv_text: str, *extra: str, master: str = "native") -> int:
    csv = tmp_path / "drive.csv"
    csv.write_text(csv_text)
    return main(["run", PROBE, "--out", str(tmp_path / "out"), "--master", master, "--set", f"inputs.file={csv}",
                 *extra])


@pytest.mark.parametrize("master", ["native", "reference"])
def test_an_input_file_drives_inputs_linearly_or_held_as_fmpy_does(fmus, tmp_path, master):
    """u from (0, 0) to (0.1, 1), then 1, then to -2 at 0.2 s: linear; w 5, 6, 7: held. The FMU reads
    the value at each step's start t_k and echoes it at t_k+1 (hand-computed reference values)."""
    assert run(tmp_path, "time,probe.u,probe.w\n0,0,5\n0.1,1,6\n0.15,1,7\n0.2,-2,7\n", master=master) == 0
    frame = pd.read_parquet(tmp_path / "out" / "timeseries.parquet").set_index("time")
    y, z = frame["probe.y"], frame["probe.z"]
    assert y.iloc[0] == 0.0 and z.iloc[0] == 5.0  # set in initialization mode at t = 0
    assert y.iloc[6] == pytest.approx(0.5, abs=1e-15) and z.iloc[6] == 5.0  # inputs at t = 0.05 s
    assert y.iloc[11] == pytest.approx(1.0, abs=1e-15) and z.iloc[11] == 6.0  # at t = 0.1 s: the sample
    assert y.iloc[19] == pytest.approx(1 - 3 * 0.03 / 0.05, abs=1e-12) and z.iloc[19] == 7.0  # at t = 0.18 s
    assert y.iloc[-1] == -2.0 and z.iloc[-1] == 7.0  # after the last sample: held


def test_both_masters_drive_inputs_to_the_same_bits(fmus, tmp_path):
    text = "time,probe.u,probe.w\n0,0.3,1\n0.013,1.7,2\n0.077,-0.2,3\n0.2,0.9,4\n"
    series = []
    for master in ("native", "reference"):
        folder = tmp_path / master
        folder.mkdir()
        assert run(folder, text, master=master) == 0
        series.append(pd.read_parquet(folder / "out" / "timeseries.parquet"))
    assert (series[0].values == series[1].values).all()


BAD = [
    ("time,probe.u\n0,0\n0.2,1\n0.1,2\n", "line 4: time 0.1 s after 0.2 s on the line before; expected strictly "
                                          "increasing times"),
    ("time,probe.u\n0,0\n0.1,nan\n", "line 3, column 'probe.u': nan; expected a finite number"),
    ("time,probe.u\n0,0\n0.1,fast\n", "line 3, column 'probe.u': 'fast' is not a number"),
    ("time,probe.uu\n0,0\n", "column 'probe.uu': probe (end_probe.fmu) has no input 'uu' (did you mean 'u'?)"),
    ("time,prob.u\n0,0\n", "column 'prob.u': unknown component 'prob' (did you mean 'probe'?)"),
    ("time,probe.y\n0,0\n", "column 'probe.y': probe (end_probe.fmu) 'y' is not an input (causality output); its inputs: u, w"),
    ("time,probe.u\n0,0,1\n", "line 2: 3 values; expected 2"),
    ("time\n0\n", "line 1: only a time column"),
    ("time,probe.u\n0,1_000\n", "line 2, column 'probe.u': '1_000' is not a plain decimal number"),
    ("time,probe.u\n0,\u0661\u0662\n", "line 2, column 'probe.u': '\u0661\u0662' is not a plain decimal number"),
]


@pytest.mark.parametrize("text, expected", BAD, ids=[b[1][:24] for b in BAD])
def test_a_bad_input_file_is_bad_input_naming_it_and_nothing_is_written(fmus, tmp_path, capsys, text, expected):
    assert run(tmp_path, text) == 2
    error = capsys.readouterr().err
    assert str(tmp_path / "drive.csv") in error and expected in error
    assert not (tmp_path / "out").exists()


def test_a_missing_input_file_is_bad_input_naming_the_key(fmus, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", PROBE, "--out", str(out), "--set", f"inputs.file={tmp_path / 'none.csv'}"]) == 2
    assert f"inputs.file: {tmp_path / 'none.csv'}: input file not found" in capsys.readouterr().err
    assert not out.exists()


def test_an_input_file_is_found_beside_the_config_that_names_it(fmus, tmp_path):
    (tmp_path / "drive.csv").write_text("time,probe.u\n0,2\n")
    config = tmp_path / "run.yaml"
    config.write_text(f"include: {PROBE}\ninputs: {{file: drive.csv}}\n")
    assert main(["run", str(config), "--out", str(tmp_path / "out")]) == 0
    assert (pd.read_parquet(tmp_path / "out" / "timeseries.parquet")["probe.y"] == 2.0).all()


def test_the_series_can_also_be_written_as_csv_reading_back_to_the_same_numbers(fmus, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", PROBE, "--out", str(out), "--set", "record.csv=true", "--set",
                 "components.probe.parameters.x0=0.1"]) == 0
    assert "(timeseries.parquet, timeseries.csv, config.yaml, run.json)" in capsys.readouterr().out
    parquet, csv = pd.read_parquet(out / "timeseries.parquet"), pd.read_csv(out / "timeseries.csv")
    assert list(csv.columns) == list(parquet.columns) == ["time", "probe.y", "probe.x", "probe.z", "probe.clock"]
    assert np.array_equal(csv.to_numpy(), parquet.to_numpy())
    assert "timeseries.csv" in json.loads((out / ".cosim-result").read_text())["files"]


def test_a_configuration_with_an_input_file_is_not_exported_as_an_ssp_without_it(fmus, tmp_path, capsys):
    (tmp_path / "drive.csv").write_text("time,probe.u\n0,2\n")
    assert main(["export-ssp", PROBE, str(tmp_path / "x.ssp"), "--set", f"inputs.file={tmp_path / 'drive.csv'}"]) == 2
    assert "inputs.file: an input file cannot be carried in an SSP" in capsys.readouterr().err
    assert not (tmp_path / "x.ssp").exists()


TYPED_TABLE = "time,p.n_in,p.m_in,p.flag_in,p.x_in\n0,4,2,0,0.5\n0.25,-7,3,1,1.5\n0.5,9,1,0,-1\n"


def _typed_probe(tmp_path, master: str) -> pd.DataFrame:
    """One type_probe driven by TYPED_TABLE through its Integer, Enumeration, Boolean and Real inputs."""
    (tmp_path / "typed.csv").write_text(TYPED_TABLE)
    config = tmp_path / "typed.yaml"
    config.write_text(f"components:\n  p: {{fmu: {FIXTURE_FMUS / 'type_probe.fmu'}}}\ninputs: {{file: typed.csv}}\n"
                      "record: {signals: [p.n_echo, p.m_echo, p.flag_echo, p.x_echo]}\n"
                      "experiment: {start: 0.0, stop: 1.0, step: 0.05}\nmetrics: {enabled: false}\n")
    assert main(["run", str(config), "--out", str(tmp_path / master), "--master", master]) == 0
    return pd.read_parquet(tmp_path / master / "timeseries.parquet")


@pytest.mark.parametrize("master", ["native", "reference"])
def test_an_input_file_drives_integer_enumeration_and_boolean_inputs_held_as_fmpy_does(fmus, tmp_path, master):
    """fmpy.simulate_fmu with the same table as `input=` (it holds every non-Real input, and
    interpolates the continuous Real one) gives the same echoes, bit for bit."""
    ours = _typed_probe(tmp_path, master)
    assert ours["p.n_echo"].dtype == np.int32 and ours["p.flag_echo"].dtype == bool
    signals = np.array([(0, 4, 2, 0, 0.5), (0.25, -7, 3, 1, 1.5), (0.5, 9, 1, 0, -1.0)],
                       dtype=[("time", float), ("n_in", float), ("m_in", float), ("flag_in", float), ("x_in", float)])
    theirs = simulate_fmu(str(FIXTURE_FMUS / "type_probe.fmu"), stop_time=1.0, step_size=0.05, output_interval=0.05,
                          input=signals, output=["n_echo", "m_echo", "flag_echo", "x_echo"])
    assert len(ours) == len(theirs) == 21
    for name in ("n_echo", "m_echo", "flag_echo", "x_echo"):
        assert ours[f"p.{name}"].tolist() == theirs[name].tolist(), name
    assert ours["p.n_echo"].tolist()[:7] == [4] * 6 + [-7]  # held: the sample at 0.25 s reaches the step from 0.25


@pytest.mark.parametrize("column, value, expected", [
    ("p.n_in", "2.5", "2.5 at t = 0.25 s; expected whole numbers within fmi2Integer's range (an Integer input)"),
    ("p.n_in", "3e9", "3000000000.0 at t = 0.25 s; expected whole numbers within fmi2Integer's range"),
    ("p.m_in", "1.5", "expected whole numbers within fmi2Integer's range (an Enumeration input)"),
    ("p.flag_in", "2", "2.0 at t = 0.25 s; expected 0 or 1 (a Boolean input)"),
    ("p.m_in", "7", "7.0 at t = 0.25 s; expected an item of m_inType (low=1, mid=2, high=3)"),
    ("p.label_in", "1", "p.label_in is a String input; an input file (numbers) drives Real, Integer, Enumeration"),
])
def test_an_input_file_value_a_typed_input_cannot_take_is_bad_input(fmus, tmp_path, capsys, column, value, expected):
    (tmp_path / "bad.csv").write_text(f"time,{column}\n0,1\n0.25,{value}\n")
    config = tmp_path / "bad.yaml"
    config.write_text(f"components:\n  p: {{fmu: {FIXTURE_FMUS / 'type_probe.fmu'}}}\ninputs: {{file: bad.csv}}\n"
                      "experiment: {start: 0.0, stop: 1.0, step: 0.05}\nmetrics: {enabled: false}\n")
    assert main(["run", str(config), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert f"bad.csv: column '{column}'" in error and expected in error and "Traceback" not in error
    assert not (tmp_path / "out").exists()


def _long_field(folder) -> str:  # noqa: ANN001
    (folder / "drive.csv").write_text("time,probe.u\n0," + "1" * 200_000 + "\n")
    return "drive.csv"


def _link_loop(folder) -> str:  # noqa: ANN001
    (folder / "loop").symlink_to("loop")
    return "loop/drive.csv"


def _dangling(folder) -> str:  # noqa: ANN001
    (folder / "drive.csv").symlink_to(folder / "nothing.csv")
    return "drive.csv"


@pytest.mark.parametrize("make, expected", [
    (_long_field, "drive.csv: line 2: field larger than field limit (131072); expected a CSV time series of numbers"),
    (_link_loop, "loop/drive.csv: a loop of symbolic links; expected a CSV time series"),
    (_dangling, "drive.csv: a symbolic link to nothing; expected a CSV time series"),
])
def test_an_input_file_no_csv_reader_can_read_is_bad_input(fmus, tmp_path, capsys, make, expected):
    """Python's csv refuses fields beyond 131 072 characters, and a path through a loop of links
    resolves nowhere: each is bad input naming the file, not an internal error."""
    path = tmp_path / make(tmp_path)
    assert main(["run", PROBE, "--out", str(tmp_path / "out"), "--set", f"inputs.file={path}"]) == 2
    error = capsys.readouterr().err
    assert expected in error and "internal error" not in error and "Traceback" not in error
    assert not (tmp_path / "out").exists()


def test_a_configuration_through_a_loop_of_links_is_bad_input(tmp_path, capsys):
    (tmp_path / "loop").symlink_to("loop")
    assert main(["run", str(tmp_path / "loop" / "run.yaml"), "--out", str(tmp_path / "out")]) == 2
    assert "loop/run.yaml: a loop of symbolic links; expected a YAML configuration file" in capsys.readouterr().err
