"""Every FMI 2.0 type connected and recorded, in both masters and both algorithms, against values
computed by hand; the typed columns of timeseries.parquet and .csv; fmpy.simulate_fmu on the same
FMU; SSP round trip; the connections FMI cannot make, refused at load time.

The type_probe fixture FMU (tests/fixtures/fmu_src/type_probe): after k steps count = k, phase =
mode = 1 + k mod 3, flag = k odd, label = "n=" k div 2, x = k / 2; each *_echo output equals its
input. tests/fixtures/configs/type_probe.yaml feeds a's outputs of every type into b's inputs and
b's mode (Enumeration) and phase (Integer) into a's Integer and Enumeration inputs; h = 0.1 s, 10 steps.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from orchestrator.cli import main
from orchestrator.config.schema import read_run_config
from orchestrator.master import Simulator
from orchestrator.system import build_system
from tests.fixture_paths import FIXTURE_CONFIGS, FIXTURE_FMUS

CONFIG = FIXTURE_CONFIGS / "type_probe.yaml"
ROWS = np.arange(11)  # row j at t = j h: after j steps


def run(master: str, algorithm: str, *overrides: str):  # noqa: ANN201 (RunResult)
    config, loaded = read_run_config(CONFIG, [f"experiment.master={algorithm}", *overrides])
    with Simulator(build_system(config, loaded)) as simulator:
        return simulator.run(master=master)


def expected(algorithm: str) -> dict[str, list]:
    """Row j of each echo, by hand. b reads a's outputs after a stepped (Gauss-Seidel, a before b:
    row j) or as they were at the step's start (Jacobi: row j - 1); a reads b's before b stepped in
    both (row j - 1); row 0 holds what initialization exchanged (row 0 of the source)."""
    read = ROWS if algorithm == "gauss-seidel" else np.maximum(ROWS - 1, 0)
    previous = np.maximum(ROWS - 1, 0)
    return {
        "a.count": list(ROWS), "a.phase": list(1 + ROWS % 3), "a.mode": list(1 + ROWS % 3),
        "a.flag": list(ROWS % 2 == 1), "a.label": [f"n={j // 2}" for j in ROWS], "a.x": list(0.5 * ROWS),
        "b.n_echo": list(read), "b.m_echo": list(1 + read % 3), "b.flag_echo": list(read % 2 == 1),
        "b.label_echo": [f"n={j // 2}" for j in read], "b.x_echo": list(0.5 * read),
        "a.n_echo": list(1 + previous % 3), "a.m_echo": list(1 + previous % 3),
        "a.flag_echo": [False] * 11, "a.label_echo": [""] * 11, "a.x_echo": [0.0] * 11,  # a's unconnected inputs
    }


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_both_masters_exchange_every_type_as_computed_by_hand(fmus, algorithm):
    native, reference = run("native", algorithm), run("reference", algorithm)
    assert native.ok and reference.ok, (native.reason, reference.reason)
    frame, reference_frame = native.frame(), reference.frame()
    pd.testing.assert_frame_equal(frame, reference_frame, check_exact=True)
    assert (native.values == reference.values).all() and native.strings == reference.strings
    assert frame["time"].to_numpy() == pytest.approx(0.1 * ROWS, abs=1e-12)
    for name, values in expected(algorithm).items():
        assert frame[name].tolist() == values, name
    every_output = {f"{c}.{v}" for c in "ab" for v in ("count", "phase", "mode", "flag", "label", "x", "n_echo",
                                                        "m_echo", "flag_echo", "label_echo", "x_echo")}
    assert set(frame.columns) == every_output | {"time"}  # record.signals '*.*' matches every type


def test_the_series_files_keep_each_type(fmus, tmp_path):
    """Through `cosim run` (the run in a child process, its strings in shared memory): parquet
    columns int32 (Integer, Enumeration), bool, string and float64; the CSV reads back to the same values."""
    out = tmp_path / "out"
    assert main(["run", str(CONFIG), "--out", str(out), "--set", "record.csv=true"]) == 0
    frame = pd.read_parquet(out / "timeseries.parquet")
    kinds = {name: str(dtype) for name, dtype in frame.dtypes.items()}
    assert kinds["a.count"] == kinds["a.mode"] == kinds["b.n_echo"] == kinds["b.m_echo"] == "int32"
    assert kinds["a.flag"] == kinds["b.flag_echo"] == "bool"
    assert kinds["time"] == kinds["a.x"] == "float64"
    assert pd.api.types.is_string_dtype(frame["a.label"]) and frame["b.label_echo"].tolist() == expected(
        "gauss-seidel")["b.label_echo"]
    csv = pd.read_csv(out / "timeseries.csv", keep_default_na=False)
    for name in ("a.count", "a.mode", "a.flag", "a.label", "b.label_echo", "a.x"):
        assert csv[name].astype(frame[name].dtype).tolist() == frame[name].tolist(), name


def test_one_probe_matches_fmpy_simulate_fmu(fmus, tmp_path):
    """The FMU alone in our compiled master and in fmpy.simulate_fmu at the same step: the Integer,
    Enumeration, Boolean and Real outputs equal (fmpy records no Strings)."""
    from fmpy import simulate_fmu

    config = {"components": {"a": {"fmu": str(FIXTURE_FMUS / "type_probe.fmu")}},
              "experiment": {"start": 0.0, "stop": 1.0, "step": 0.1}, "metrics": {"enabled": False}}
    path = tmp_path / "one.yaml"
    path.write_text(yaml.safe_dump(config))
    run_config, loaded = read_run_config(path, [])
    with Simulator(build_system(run_config, loaded)) as simulator:
        ours = simulator.run().frame()
    names = ["count", "phase", "mode", "flag", "x"]
    theirs = simulate_fmu(str(FIXTURE_FMUS / "type_probe.fmu"), stop_time=1.0, step_size=0.1, output_interval=0.1,
                          output=names)
    assert len(theirs) == len(ours)
    for name in names:
        assert ours[f"a.{name}"].tolist() == theirs[name].tolist(), name


def test_an_exported_ssp_carries_every_type_and_runs_the_same(fmus, tmp_path, capsys):
    ssp = tmp_path / "types.ssp"
    assert main(["export-ssp", str(CONFIG), str(ssp)]) == 0
    from orchestrator.ssp.read import read_package

    package = read_package(ssp)
    kinds = {(c.name, k.name): k.type for c in package.ssd.system.elements for k in c.connectors}
    assert kinds[("a", "count")] == "Integer" and kinds[("a", "mode")] == "Enumeration"
    assert kinds[("a", "flag")] == "Boolean" and kinds[("a", "label")] == "String" and kinds[("b", "label_in")] == "String"
    assert [e.items for e in package.ssd.enumerations][0] == [("low", 1), ("mid", 2), ("high", 3)]
    assert main(["run", str(ssp), "--out", str(tmp_path / "ssp")]) == 0
    assert main(["run", str(CONFIG), "--out", str(tmp_path / "yaml")]) == 0
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "ssp" / "timeseries.parquet"),
                                  pd.read_parquet(tmp_path / "yaml" / "timeseries.parquet"), check_exact=True)


@pytest.mark.parametrize("master", ["native", "reference"])
def test_a_full_string_table_fails_the_run_naming_the_signal(fmus, master, monkeypatch):
    """With 1 byte kept per entry, 4 String slots x 11 rows: 44 bytes, 48 as allocated (whole 8-byte
    words). The initial values take 13 ("n=0" x 3 and ""), each change 4; a.label, b.label and
    b.label_echo change at t = 0.2 and 0.4 (37 bytes); in the step from 0.5 a.label's and b.label's
    "n=3" fit (45) and b.label_echo's does not: both masters end the run there, alike."""
    monkeypatch.setattr("orchestrator.master.strings.BYTES_PER_ENTRY", 1)
    result = run(master, "gauss-seidel")
    assert result.status == "failed"
    assert result.reason.startswith("b.label_echo: no room for another String value at t = 0.5 s")
    assert len(result.time) == 6 and result.strings[-1] == "n=3"


def _write(tmp_path: Path, **changes) -> Path:
    config = yaml.safe_load(CONFIG.read_text())
    config["components"] = {name: {"fmu": str(FIXTURE_FMUS / "type_probe.fmu")} for name in "ab"}
    config.update(changes)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


@pytest.mark.parametrize("source, target, types", [
    ("a.x", "b.n_in", "(Real) -> b.n_in (Integer)"),
    ("a.count", "b.x_in", "(Integer) -> b.x_in (Real)"),
    ("a.flag", "b.n_in", "(Boolean) -> b.n_in (Integer)"),
    ("a.label", "b.flag_in", "(String) -> b.flag_in (Boolean)"),
    ("a.mode", "b.label_in", "(Enumeration) -> b.label_in (String)"),
])
def test_a_connection_fmi_cannot_make_is_refused_at_load_time(fmus, tmp_path, capsys, source, target, types):
    path = _write(tmp_path, connections=[{"from": source, "to": target}])
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    message = capsys.readouterr().err
    assert f"bad.yaml: connections.0: {source} {types}: a " in message
    assert "same type (Real, Integer, Boolean, String, Enumeration), or an Integer and an Enumeration" in message
    assert "Traceback" not in message and not (tmp_path / "out").exists()


def test_a_limit_on_a_non_real_signal_is_refused(fmus, tmp_path, capsys):
    path = _write(tmp_path, experiment={"start": 0.0, "stop": 1.0, "step": 0.1, "limits": {"a.count": [0, 5]}})
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    message = capsys.readouterr().err
    assert "experiment.limits.a.count: 'a.count' is a Integer variable; limits apply to Real signals" in message
    assert not (tmp_path / "out").exists()


def test_parameters_of_every_type_are_set(fmus):
    """n0 = 5 (Integer), shift = 2 (Enumeration), invert (Boolean), prefix "k=" (String): at the start
    count = 5, phase = 1 + (5 + 2 - 1) mod 3 = 1, flag = (5 odd) xor invert = false, label = "k=2"."""
    result = run("native", "gauss-seidel", "components.a.parameters.n0=5", "components.a.parameters.shift=2",
                 "components.a.parameters.invert=true", "components.a.parameters.prefix=k=")
    first = result.frame().iloc[0]
    assert (first["a.count"], first["a.phase"], first["a.flag"], first["a.label"]) == (5, 1, False, "k=2")


def test_the_string_series_survives_a_crash_of_the_run(fmus, tmp_path, capsys):
    """The pair beside crash_probe, which raises SIGSEGV in fmi2DoStep from t = 0.5 s (after a and b
    stepped, in the configuration's order): `cosim run` exits 1 and writes the series up to 0.5 s, its
    String columns read back from the memory the crashed child shared."""
    config = yaml.safe_load(CONFIG.read_text())
    config["components"] = {**{name: {"fmu": str(FIXTURE_FMUS / "type_probe.fmu")} for name in "ab"},
                            "probe": {"fmu": str(FIXTURE_FMUS / "crash_probe.fmu"), "parameters": {"crash_after": 0.5}}}
    path = tmp_path / "crash.yaml"
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 1
    assert "probe (crash_probe.fmu) crashed with signal SIGSEGV" in capsys.readouterr().out
    frame = pd.read_parquet(tmp_path / "out" / "timeseries.parquet")
    assert frame["time"].iloc[-1] == pytest.approx(0.5) and len(frame) == 6
    assert frame["b.label_echo"].tolist() == expected("gauss-seidel")["b.label_echo"][:6]
    assert frame["a.count"].dtype == np.int32 and frame["a.flag"].tolist() == expected("gauss-seidel")["a.flag"][:6]


def test_the_string_table_is_sized_for_the_slots_the_layout_gives_strings(fmus):
    """RecordBuffers sizes the table from System.string_outputs() without building the layout."""
    from orchestrator.master.loaded import signal_layout

    config, loaded = read_run_config(CONFIG)
    system = build_system(config, loaded)
    layout = signal_layout(system)
    assert {layout.slots[slot] for slot in layout.string_slots} == system.string_outputs() == {
        "a.label", "b.label", "a.label_echo", "b.label_echo"}


@pytest.mark.parametrize("value, message", [
    ("9", "9 is not an item of shiftType (Enumeration parameter; items low=1, mid=2, high=3)"),
    ("0", "0 is not an item of shiftType"),
    ("mdi", "'mdi' is not an item of the enumeration (Enumeration parameter; items low=1, mid=2, high=3) "
            "(did you mean 'mid'?)"),
    ("1.5", "1.5 is not an item of the enumeration"),
    ("true", "True is not an item of the enumeration"),
])
def test_an_enumeration_parameter_takes_only_its_items(fmus, tmp_path, capsys, value, message):
    assert main(["run", str(CONFIG), "--set", f"components.a.parameters.shift={value}",
                 "--out", str(tmp_path / "out")]) == 2
    assert f"components.a.parameters.shift: {message}" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_an_enumeration_parameter_is_set_by_item_name_or_value(fmus):
    """shift = high (3) and shift = 3 give the same phases: 1 + (k + 2) mod 3."""
    by_name, by_value = run("native", "gauss-seidel", "components.a.parameters.shift=high"), \
        run("native", "gauss-seidel", "components.a.parameters.shift=3")
    assert by_name.frame()["a.phase"].tolist() == by_value.frame()["a.phase"].tolist() == list(1 + (ROWS + 2) % 3)
