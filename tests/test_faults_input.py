"""Bad input in arguments, config values and their cost: names that are not UTF-8, numbers past
Python's limits, include fan-outs and long lists, long values in messages, vehicle data a run cannot
change, one reading of numbers and booleans under every key, and a decimation longer than the run.

Each refusal asserts exit 2, a message naming the key, file or value, and that nothing was written
(the helpers of tests/test_bad_input.py run `cosim` in-process in an empty folder).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from orchestrator.cli import main
from orchestrator.config.loader import load_config
from orchestrator.paths import project_root
from tests.test_bad_input import ISO, QUICK, check, run_case, yaml_run

NOT_UTF8 = os.fsdecode(b"r\xff\xfe")  # how Python hands over an argument holding bytes that are not UTF-8
DIGITS_5000 = "9" * 5000


def _fan_out(levels: int, width: int) -> dict[str, str]:
    """l1.yaml .. lN.yaml, each including the next `width` times, under a run config c.yaml."""
    files = {f"l{k}.yaml": "include: [" + ", ".join([f"l{k + 1}.yaml"] * width) + "]\n" for k in range(1, levels)}
    files[f"l{levels}.yaml"] = "seed: 1\n"
    files["c.yaml"] = yaml_run("").replace("include: [", "include: [l1.yaml, ")
    return files


def _many_values(n: int) -> str:
    return "vehicle_notes:\n" + "".join(f"  k{k}: 1\n" for k in range(n))


CASES = [
    # W11: arguments that are not UTF-8
    run_case("out-not-utf8", "run", ISO, *QUICK, "--out", NOT_UTF8, says=["r\\xff\\xfe", "not UTF-8"]),
    run_case("set-not-utf8", "run", ISO, *QUICK, "--set", "components.road.parameters.mode=" + NOT_UTF8,
             says=["mode=r\\xff\\xfe", "not UTF-8"]),
    run_case("config-not-utf8", "run", NOT_UTF8 + ".yaml", says=["r\\xff\\xfe.yaml", "not UTF-8"]),
    run_case("metrics-folder-not-utf8", "metrics", NOT_UTF8, says=["r\\xff\\xfe", "not UTF-8"]),
    # W12: an integer past Python's int-string conversion limit
    run_case("set-5000-digits", "run", ISO, "--set", "experiment.stop=" + DIGITS_5000,
             says=["--set experiment.stop", "more than 4,300 digits"]),
    run_case("file-5000-digits", "run", "c.yaml", says=["c.yaml", "more than 4,300 digits"],
             files={"c.yaml": yaml_run(f"seed: {DIGITS_5000}\n")}),
    # W13: the cost of a configuration
    run_case("include-fan-out", "run", "c.yaml", says=["include", "at most 100"], files=_fan_out(4, 10)),
    run_case("values-over-includes", "run", "c.yaml", says=["100,000 values"],
             files={"a.yaml": _many_values(30_000), "b.yaml": _many_values(30_000).replace("k", "j"),
                    "c.yaml": yaml_run("").replace("include: [", "include: [a.yaml, b.yaml, ")}),
    run_case("record-many-patterns", "run", "c.yaml", says=["c.yaml", "record.signals", "at most 1,000"],
             files={"c.yaml": yaml_run("record: {signals: [" + ", ".join(f"'body.seat_{'*' * k}'" for k in range(1, 1200))
                                       + "]}\n")}),
    # W14: a long value is shortened where a message quotes it
    run_case("long-string-parameter", "run", ISO, *QUICK, "--set", "components.road.parameters.mode=" + "i" * 100_000,
             says=["components.road.parameters.mode", "(100,000 characters)"]),
    run_case("long-literal", "run", "c.yaml", says=["c.yaml", "experiment.master", "(100,000 characters)"],
             files={"c.yaml": yaml_run("").replace("step: 0.001}", f"step: 0.001, master: {'x' * 100_000}}}")}),
    # W16: vehicle data the FMUs were built from
    run_case("set-vehicle", "run", ISO, *QUICK, "--set", "vehicle.tire.stiffness.value=1",
             says=["--set", "vehicle.tire.stiffness.value", "cosim build", "components.tire.parameters.stiffness",
                   "components.body.parameters.tire_k_static"]),
    run_case("file-vehicle", "run", "c.yaml", says=["c.yaml", "vehicle.chassis.mass.value",
                                                    "components.body.parameters.chassis_mass"],
             files={"c.yaml": yaml_run("vehicle: {chassis: {mass: {value: 1000.0}}}\n")}),
    run_case("set-vehicle-new-key", "run", ISO, *QUICK, "--set", "vehicle.x=1", says=["vehicle.x", "is not in"]),
    # W18: one rule for numbers and booleans
    run_case("quoted-number-parameter", "run", ISO, *QUICK, "--set", 'components.susp.parameters.k_front="2e5"',
             says=["k_front", "the text '2e5'", "without quotes"]),
    run_case("quoted-number-stop", "run", "c.yaml", says=["c.yaml", "experiment.stop", "the text '0.01'"],
             files={"c.yaml": yaml_run("").replace("stop: 0.01", 'stop: "0.01"')}),
    run_case("quoted-seed", "run", ISO, *QUICK, "--set", "seed='7'", says=["seed", "the text '7'"]),
    run_case("zero-for-false", "run", ISO, "--set", "experiment.stop=0.01", "--set", "metrics.enabled=0",
             says=["metrics.enabled", "expected true or false, found 0"]),
    run_case("quoted-limit", "run", ISO, *QUICK, "--set", 'experiment.limits={body.z_s: ["1", 2]}',
             says=["experiment.limits", "body.z_s[0]", "the text '1'"]),
    run_case("boolean-parameter-one", "run", ISO, *QUICK, "--set", "components.body.parameters.integrator_order=true",
             says=["integrator_order", "not an integer"]),
    # A026: a decimation longer than the run
    run_case("decimation-past-the-run", "run", ISO, *QUICK, "--set", "record.decimation=1e12",
             says=["record", "decimation 1,000,000,000,000", "at most 10"]),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_refused_named_and_writes_nothing(case, fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    message = check(case, tmp_path, capsys, monkeypatch)
    assert len(message) < 3_000, f"a message of {len(message):,} characters"


def test_numbers_in_exponent_form_are_numbers_in_every_file(fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    """YAML 1.1 reads 2e5 and 1e-2 as text: a parameter and experiment.stop both take them."""
    monkeypatch.chdir(tmp_path)
    config = yaml_run("").replace("stop: 0.01, step: 0.001", "stop: 1e-2, step: 1e-3")
    (tmp_path / "c.yaml").write_text(config + "components: {susp: {parameters: {k_front: 2e5}}}\n")
    assert main(["run", "c.yaml", "--out", "r"]) == 0, capsys.readouterr().err
    saved = yaml.safe_load((tmp_path / "r" / "config.yaml").read_text())
    assert saved["components"]["susp"]["parameters"]["k_front"] == 200000.0
    assert saved["experiment"]["stop"] == 0.01


def test_an_integral_float_is_an_integer_parameter(fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    monkeypatch.chdir(tmp_path)
    assert main(["run", ISO, *QUICK, "--set", "components.body.parameters.integrator_order=2.0", "--out", "r"]) == 0, \
        capsys.readouterr().err


def test_a_repeated_signal_pattern_is_matched_once(fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    monkeypatch.chdir(tmp_path)
    (tmp_path / "c.yaml").write_text(yaml_run("record: {signals: [" + ", ".join(["'body.seat_*'"] * 50_000) + "]}\n"))
    started = time.perf_counter()
    assert main(["run", "c.yaml", "--out", "r"]) == 0, capsys.readouterr().err
    assert time.perf_counter() - started < 30  # 70 s for 200 000 before each pattern was matched once


def test_overriding_a_large_mapping_costs_linear_time(tmp_path):  # noqa: ANN001
    parameters = "components:\n  x:\n    parameters:\n" + "".join(f"      p{k}: 1\n" for k in range(20_000))
    (tmp_path / "a.yaml").write_text(parameters)
    (tmp_path / "b.yaml").write_text("include: a.yaml\n" + parameters.replace(": 1\n", ": 2\n"))
    started = time.perf_counter()
    loaded = load_config(tmp_path / "b.yaml")
    assert time.perf_counter() - started < 15  # minutes while every override scanned every origin
    assert loaded.origin(("components", "x", "parameters", "p7")) == str(tmp_path / "b.yaml")
    assert loaded.data["components"]["x"]["parameters"]["p7"] == 2


def test_an_output_encoding_that_cannot_show_the_folder_does_not_fail_the_run(fmus, tmp_path):  # noqa: ANN001
    env = {**os.environ, "PYTHONIOENCODING": "ascii", "PYTHONPATH": str(project_root())}
    done = subprocess.run([sys.executable, "-m", "orchestrator", "run", ISO, *QUICK, "--out", "rés✓"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, encoding="ascii",
                          errors="replace", timeout=120)
    assert done.returncode == 0, done.stderr
    assert "r\\xe9s\\u2713" in done.stdout and (tmp_path / "rés✓" / "timeseries.parquet").is_file()


def test_a_name_not_utf8_reached_through_a_link_is_bad_input(fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    monkeypatch.chdir(tmp_path)
    folder = Path(os.fsdecode(bytes(tmp_path) + b"/d\xff"))
    folder.mkdir()
    (tmp_path / "d").symlink_to(folder)
    road = project_root() / "fmus" / "road.fmu"
    (folder / "road.fmu").write_bytes(road.read_bytes())
    (folder / "c.yaml").write_text(yaml_run("components: {road: {fmu: road.fmu}}\n"))
    before = sorted(p.name for p in tmp_path.iterdir())
    code = main(["run", "d/c.yaml", "--out", "r"])
    message = capsys.readouterr().err
    assert code == 2 and "d\\xff" in message and "not UTF-8" in message, message
    assert sorted(p.name for p in tmp_path.iterdir()) == before
