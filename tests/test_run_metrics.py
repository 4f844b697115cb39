"""`cosim run` reports the ISO 2631-1 and tire-load metrics; `cosim metrics DIR` recomputes them."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from orchestrator.metrics import seat_metrics
from orchestrator.paths import configs_dir

RUNS = configs_dir() / "runs"
REQUIRED = ["a_wx", "a_wy", "a_wz", "a_v", "vdv_x", "vdv_y", "vdv_z", "vdv_8h", "a8", "tire_force_rms_sum",
            "crest_x", "crest_y", "crest_z", "directive_2002_44"]


def cosim(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def iso_run(tmp_path_factory, fmus):
    out = tmp_path_factory.mktemp("run") / "passive_iso_f"
    result = cosim("run", str(RUNS / "passive_iso_f.yaml"), "--set", "experiment.stop=10", "--out", str(out))
    assert result.returncode == 0, result.stdout + result.stderr
    return out, result.stdout


def test_run_writes_and_prints_the_metrics(iso_run):
    out, stdout = iso_run
    metrics = json.loads((out / "metrics.json").read_text())
    assert all(key in metrics for key in REQUIRED)
    assert set(metrics["directive_2002_44"]) == {"a8_action", "a8_limit", "vdv_action", "vdv_limit"}
    assert "ISO 2631-1: a_w x/y/z" in stdout and "Directive 2002/44/EC" in stdout
    # the numbers are those of the metrics functions on the saved signals
    frame = pd.read_parquet(out / "timeseries.parquet")
    fs = 1.0 / np.median(np.diff(frame["time"]))
    direct = seat_metrics(frame["body.seat_ax"], frame["body.seat_ay"], frame["body.seat_az"], fs)
    assert metrics["a_v"] == pytest.approx(direct["a_v"], rel=1e-12)
    wheels = [c for c in frame.columns if c.startswith("tire.tire_fz_")]
    expected = sum(np.sqrt(np.mean((frame[w] - frame[w].iloc[0]) ** 2)) for w in wheels)
    assert metrics["tire_force_rms_sum"] == pytest.approx(expected, rel=1e-12)
    assert metrics["tire_force_rms_sum"] > 1000.0  # class F terrain shakes the tires


def test_metrics_command_recomputes_without_simulating(iso_run, tmp_path):
    out, _ = iso_run
    original = json.loads((out / "metrics.json").read_text())
    result = cosim("metrics", str(out))
    assert result.returncode == 0, result.stderr
    assert json.loads((out / "metrics.json").read_text())["a_v"] == original["a_v"]
    changed = cosim("metrics", str(out), "--set", "metrics.skip=3", "--set", "metrics.exposure=14400")
    assert changed.returncode == 0, changed.stderr
    recomputed = json.loads((out / "metrics.json").read_text())
    assert recomputed["duration"] == pytest.approx(original["duration"] - 3.0, abs=2e-3)
    assert recomputed["a_v"] != original["a_v"]
    assert recomputed["a8"] == pytest.approx(recomputed["a8"])  # computed, not zero
    assert recomputed["a8"] > 0


def test_a_run_too_short_for_its_metrics_is_refused_before_it_starts(tmp_path, fmus):
    """The ISO weightings need 2.59 s of record: a 1 s run with metrics is bad input, nothing written."""
    out = tmp_path / "short"
    result = cosim("run", str(RUNS / "passive_iso_f.yaml"), "--set", "experiment.stop=1", "--out", str(out))
    assert result.returncode == 2
    assert "experiment.stop" in result.stderr and "2.59 s" in result.stderr and "metrics.enabled=false" in result.stderr
    assert not out.exists() and not list(tmp_path.iterdir())


def test_a_still_seat_has_no_crest_factor_and_the_run_succeeds(tmp_path, fmus):
    """configs/runs/static_flat.yaml: a machine at rest has an all-zero weighted seat signal on some
    axis, whose crest factor (peak/rms) is 0/0: null in metrics.json with the reason, exit code 0."""
    out = tmp_path / "still"
    result = cosim("run", str(RUNS / "static_flat.yaml"), "--out", str(out))
    assert result.returncode == 0, result.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["undefined"] and all(metrics[key] is None for key in metrics["undefined"])
    assert all("crest factor" in reason for reason in metrics["undefined"].values())


def test_metrics_signals_must_exist(tmp_path, fmus):
    result = cosim("run", str(RUNS / "passive_iso_f.yaml"), "--set", "metrics.seat.z=body.seat_azz",
                   "--out", str(tmp_path / "x"))
    assert result.returncode == 2 and "metrics.seat.z" in result.stderr and "did you mean 'body.seat_az'" in result.stderr
    assert not (tmp_path / "x").exists()


def test_an_axis_left_null_is_not_measured(iso_run, tmp_path):
    """metrics.seat.x and .y null (a machine with a vertical sensor only): their metrics are null with
    the reason, and the totals are those of z alone: a_v = a_wz (k_z = 1, ISO 2631-1 §7.2.3) and
    A(8) = a_wz for a run standing for the whole day."""
    out, _ = iso_run
    copies = {}
    for name, settings in (("all", []), ("z_only", ["--set", "metrics.seat.x=null", "--set", "metrics.seat.y=null"])):
        copy = copies[name] = tmp_path / name
        copy.mkdir()
        for file in ("timeseries.parquet", "config.yaml", ".cosim-result"):
            (copy / file).write_bytes((out / file).read_bytes())
        result = cosim("metrics", str(copy), *settings)
        assert result.returncode == 0, result.stderr
    assert "a_w x/y/z - / - /" in result.stdout
    metrics = json.loads((copies["z_only"] / "metrics.json").read_text())
    full = json.loads((copies["all"] / "metrics.json").read_text())
    for metric in ("a_wx", "vdv_x", "crest_x", "mtvv_x", "a_wy", "vdv_y", "crest_y", "mtvv_y"):
        assert metrics[metric] is None and "metrics.seat" in metrics["undefined"][metric]
    assert metrics["a_wz"] == full["a_wz"]
    assert metrics["a_v"] == pytest.approx(full["a_wz"], rel=1e-12)
    assert metrics["a8"] == pytest.approx(full["a_wz"], rel=1e-12)
    assert metrics["tire_force_rms_sum"] == full["tire_force_rms_sum"]


def test_no_seat_axis_gives_unknown_totals_not_zero(iso_run, tmp_path):
    """All three seat axes null, the tire forces measured: a_v, A(8) and VDV(8h) are null with the
    reason (a machine without a seat sensor has unknown exposure, not zero), the Directive's flags
    are null, and the tire metric is computed as with a seat."""
    out, _ = iso_run
    copy = tmp_path / "no_seat"
    copy.mkdir()
    for file in ("timeseries.parquet", "config.yaml", ".cosim-result"):
        (copy / file).write_bytes((out / file).read_bytes())
    result = cosim("metrics", str(copy), *[a for axis in "xyz" for a in ("--set", f"metrics.seat.{axis}=null")])
    assert result.returncode == 0, result.stderr
    assert "no seat signal measured" in result.stdout
    metrics = json.loads((copy / "metrics.json").read_text())
    assert all(metrics[m] is None and "null" in metrics["undefined"][m] for m in ("a_v", "a8", "vdv_8h"))
    assert metrics["directive_2002_44"] is None
    assert metrics["tire_force_rms_sum"] > 1000.0
