"""Faults in SSPs, staging folders and `cosim metrics` folders: what an SSP says twice or that
contradicts its FMUs is refused naming the member, the element and its line; a folder named like a
staging folder is removed only when provably a killed run's; `cosim metrics` refuses special files
without waiting on them, and a series that does not fit its config."""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import pytest

from orchestrator.cli import main
from tests.test_bad_input import ISO, QUICK, Case, archive_with_member_edited, check, exported_ssp  # noqa: F401

SSV = "resources/parameters.ssv"
SSD = "SystemStructure.ssd"
RUN_SSP = ["run", "iso.ssp", *QUICK]


def _ssp_with(source: Path, target: Path, member: str, edit) -> None:  # noqa: ANN001
    target.write_bytes(archive_with_member_edited(source, member, edit))


def _first_parameter_twice(text: str) -> str:
    """The first ssv:Parameter of the text (inline or a .ssv) given twice, on its own lines."""
    match = re.search(r"<ssv:Parameter name=\"[^\"]+\">.*?</ssv:Parameter>", text, flags=re.S)
    return text[:match.end()] + "\n    " + match.group(0) + text[match.end():]


def _road_connector(kind_from: str, kind_to: str, name: str = "hub_x_fl"):  # noqa: ANN202
    return lambda t: re.sub(rf'(<ssd:Component name="road".*?<ssd:Connector name="{name}" kind="){kind_from}',
                            rf"\g<1>{kind_to}", t, count=1, flags=re.S)


def _without_road_connector(text: str) -> str:
    return re.sub(r'(<ssd:Component name="road".*?)<ssd:Connector name="hub_x_fl" kind="input">.*?</ssd:Connector>',
                  r"\1", text, count=1, flags=re.S)


def _annotation_json(edit):  # noqa: ANN001, ANN202
    def apply(text: str) -> str:
        a = text.index("<cosim:Experiment>") + len("<cosim:Experiment>")
        b = text.index("</cosim:Experiment>")
        return text[:a] + edit(text[a:b]) + text[b:]
    return apply


def _annotation_twice(text: str) -> str:
    match = re.search(r'<ssc:Annotation type="org.forestry-cosim.experiment">.*?</ssc:Annotation>', text, flags=re.S)
    return text[:match.end()] + match.group(0) + text[match.end():]


SSP_REFUSALS = [
    ("second-system", SSD, lambda t: t.replace("</ssd:SystemStructureDescription>",
                                               '<ssd:System name="second"/></ssd:SystemStructureDescription>'),
     [SSD, "second ssd:System 'second'", "(line ", "expected one system"]),
    ("nested-system", SSD, lambda t: t.replace("<ssd:Elements>", '<ssd:Elements><ssd:System name="sub"/>', 1),
     ["nested system 'sub'"]),
    ("ssv-parameter-twice", SSV, _first_parameter_twice,
     [SSV, "parameter 'body.speed' (line 7)", "second time", "first at line 4", "expected each parameter once"]),
    ("inline-parameter-twice", SSD, _first_parameter_twice,
     [SSD, "Component 'body'", "parameter 'speed' (line", "second time"]),
    ("connector-twice", SSD, lambda t: re.sub(r'(<ssd:Connector name="chassis_mass" kind="parameter">.*?</ssd:Connector>)',
                                               r"\1\1", t, count=1, flags=re.S),
     [SSD, "Connector 'chassis_mass'", "declared a second time", "first at line"]),
    ("annotation-key-twice", SSD, _annotation_json(lambda a: a.replace('"seed": ', '"seed": 1, "seed": ', 1)),
     [SSD, "org.forestry-cosim.experiment", "key 'seed' is given twice"]),
    ("annotation-nested-key-twice", SSD, _annotation_json(lambda a: a.replace('"step": ', '"step": 0.002, "step": ', 1)),
     ["key 'step' is given twice"]),
    ("annotation-twice", SSD, _annotation_twice, ["org.forestry-cosim.experiment", "given 2 times"]),
    ("model-exchange", SSD, lambda t: t.replace('<ssd:Component name="road"',
                                                '<ssd:Component name="road" implementation="ModelExchange"', 1),
     [SSD, "Component 'road'", 'implementation="ModelExchange"']),
    ("connection-to-undeclared-connector", SSD, _without_road_connector,
     [SSD, "Connection 0 (line", "endConnector 'hub_x_fl'", "Component 'road' declares"]),
    ("connector-kind-contradicts-fmu", SSD, _road_connector("input", "output"),
     [SSD, "Component 'road' Connector 'hub_x_fl' (line", 'kind="output"', 'causality "input"', 'expected kind="input"']),
    ("parameter-connector-as-input", SSD, lambda t: t.replace('<ssd:Connector name="chassis_mass" kind="parameter">',
                                                              '<ssd:Connector name="chassis_mass" kind="input">', 1),
     ["Connector 'chassis_mass'", 'kind="input"', 'expected kind="parameter"']),
    ("connector-of-no-variable", SSD, lambda t: t.replace('<ssd:Connector name="chassis_mass" kind="parameter">',
                                                          '<ssd:Connector name="chassis_mas" kind="parameter">', 1),
     ["Connector 'chassis_mas'", "body.fmu has no variable 'chassis_mas'", "did you mean 'chassis_mass'"]),
    ("connector-type-contradicts-fmu", SSD,
     lambda t: re.sub(r'(<ssd:Connector name="chassis_mass" kind="parameter">\s*)<ssc:Real unit="kg" />',
                      r"\1<ssc:Boolean />", t, count=1),
     ["Connector 'chassis_mass'", "ssc:Boolean", "as Real", "expected ssc:Real"]),
    ("connector-unit-contradicts-fmu", SSD,
     lambda t: re.sub(r'(<ssd:Connector name="chassis_mass" kind="parameter">\s*)<ssc:Real unit="kg" />',
                      r'\1<ssc:Real unit="m" />', t, count=1),
     ["Connector 'chassis_mass'", 'unit "m"', 'in "kg"', "converts no units"]),
    ("parameter-value-in-another-unit", SSV,
     lambda t: t.replace('<ssv:Real value="1.6667" />', '<ssv:Real value="6.0" unit="km/h" />', 1),
     [SSV, "parameter 'body.speed' (line 4)", 'unit "km/h"', 'in "m/s"', "converts no units"]),
]


@pytest.mark.parametrize("member, edit, says", [case[1:] for case in SSP_REFUSALS],
                         ids=[case[0] for case in SSP_REFUSALS])
def test_an_ssp_that_says_a_thing_twice_or_contradicts_its_fmus_is_refused(member, edit, says, exported_ssp,
                                                                            tmp_path, capsys, monkeypatch):  # noqa: ANN001
    _ssp_with(exported_ssp, tmp_path / "iso.ssp", member, edit)
    check(Case("ssp", RUN_SSP, 2, ["iso.ssp", *says]), tmp_path, capsys, monkeypatch)


def _run_ssp(folder: Path, monkeypatch) -> dict:  # noqa: ANN001
    monkeypatch.chdir(folder)
    assert main([*RUN_SSP, "--out", "r"]) == 0
    from orchestrator.config.loader import load_config

    return load_config(folder / "r" / "config.yaml").data


def test_inline_parameter_values_of_a_binding_are_read(exported_ssp, tmp_path, monkeypatch, capsys):  # noqa: ANN001
    """A system binding whose set is inline (ssd:ParameterValues), not a source file, is applied."""
    inline = ('<ssd:ParameterBinding type="application/x-ssp-parameter-set"><ssd:ParameterValues>'
              '<ssv:ParameterSet version="1.0" name="p"><ssv:Parameters><ssv:Parameter name="body.speed">'
              '<ssv:Real value="0.5"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>'
              '</ssd:ParameterBinding>')
    _ssp_with(exported_ssp, tmp_path / "iso.ssp", SSD, lambda t: re.sub(
        r'<ssd:ParameterBinding type="application/x-ssp-parameter-set" source="resources/parameters.ssv" ?/>',
        inline, t, count=1))
    assert _run_ssp(tmp_path, monkeypatch)["components"]["body"]["parameters"]["speed"] == 0.5
    assert "body.speed = 0.5" in capsys.readouterr().err  # it overrides the component's own value, said


def test_a_parameter_value_in_the_fmus_own_unit_is_accepted(exported_ssp, tmp_path, monkeypatch):  # noqa: ANN001
    _ssp_with(exported_ssp, tmp_path / "iso.ssp", SSV,
              lambda t: t.replace('<ssv:Real value="1.6667" />', '<ssv:Real value="1.25" unit="m/s" />', 1))
    assert _run_ssp(tmp_path, monkeypatch)["components"]["body"]["parameters"]["speed"] == 1.25


# ---- folders named like staging folders ---------------------------------------------------------------

@pytest.mark.parametrize("name", [".r.staging-1", ".r.staging-999999", ".out.old-42"])
def test_out_may_not_take_a_name_cosim_gives_its_temporary_folders(name, fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    check(Case("out-staging-name", ["run", ISO, *QUICK, "--out", name], 2, [f"--out {name}", "temporary folders"]),
          tmp_path, capsys, monkeypatch)


def _result_folder(tmp_path: Path, name: str) -> Path:
    """A finished result folder at tmp_path/name, made by a run into another name and renamed."""
    assert main(["run", ISO, *QUICK, "--out", "made"]) == 0
    return (tmp_path / "made").rename(tmp_path / name)


def _tree(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def test_a_result_folder_named_like_a_staging_folder_survives_the_next_run(fmus, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    monkeypatch.chdir(tmp_path)
    kept = _result_folder(tmp_path, ".r.staging-1")
    before = _tree(kept)
    capsys.readouterr()
    assert main(["run", ISO, *QUICK, "--out", "r"]) == 0
    assert _tree(kept) == before and (tmp_path / "r" / ".cosim-result").is_file()
    err = capsys.readouterr().err
    assert f"left {kept} alone" in err and "it is a result folder" in err


def _abandoned(tmp_path: Path, lists: list[str], holds: dict[str, str], pid: int = 2**22 + 99) -> Path:
    """A staging folder as a killed run leaves it: its lock file (pid, then the files it wrote) and files."""
    staging = tmp_path / f".r.staging-{pid}"
    staging.mkdir()
    (staging / ".cosim-staging").write_text("\n".join([str(pid), *lists]) + "\n")
    for name, text in holds.items():
        (staging / name).write_text(text)
    return staging


def test_a_staging_folder_a_killed_run_left_is_removed(fmus, tmp_path, monkeypatch):  # noqa: ANN001
    monkeypatch.chdir(tmp_path)
    staging = _abandoned(tmp_path, ["timeseries.parquet", "config.yaml"], {"timeseries.parquet": "half written"})
    assert main(["run", ISO, *QUICK, "--out", "r"]) == 0
    assert not staging.exists()


@pytest.mark.parametrize("variant", ["no-lock-file", "unlisted-file", "lock-is-a-fifo", "marker"])
def test_a_staging_named_folder_that_is_not_provably_abandoned_is_left_alone(variant, fmus, tmp_path, capsys,
                                                                             monkeypatch):  # noqa: ANN001
    monkeypatch.chdir(tmp_path)
    staging = _abandoned(tmp_path, ["timeseries.parquet"], {"timeseries.parquet": "mine"})
    if variant == "no-lock-file":
        (staging / ".cosim-staging").unlink()
    elif variant == "unlisted-file":
        (staging / "config.yaml").write_text("mine too")
    elif variant == "lock-is-a-fifo":
        (staging / ".cosim-staging").unlink()
        os.mkfifo(staging / ".cosim-staging")
    else:
        (staging / ".cosim-result").write_text(json.dumps({"files": ["timeseries.parquet"]}))
    names = sorted(p.name for p in staging.iterdir())
    assert main(["run", ISO, *QUICK, "--out", "r"]) == 0
    assert sorted(p.name for p in staging.iterdir()) == names and (staging / "timeseries.parquet").read_text() == "mine"
    assert f"left {staging} alone" in capsys.readouterr().err


# ---- cosim metrics of a folder that is not as cosim wrote it ---------------------------------------------

@pytest.fixture(scope="module")
def finished_run(tmp_path_factory, fmus) -> Path:  # noqa: ANN001
    folder = tmp_path_factory.mktemp("finished")
    cwd = Path.cwd()
    os.chdir(folder)
    try:
        assert main(["run", ISO, "--set", "experiment.stop=3", "--out", "r"]) == 0
    finally:
        os.chdir(cwd)
    return folder / "r"


def test_metrics_of_the_folder_as_written_are_computed(finished_run, tmp_path, monkeypatch):  # noqa: ANN001
    shutil.copytree(finished_run, tmp_path / "r")
    monkeypatch.chdir(tmp_path)
    assert main(["metrics", "r"]) == 0


@pytest.mark.parametrize("name", [".cosim-result", "config.yaml", "timeseries.parquet", "run.json"])
def test_metrics_refuses_a_named_pipe_in_the_folder_without_waiting(name, finished_run, tmp_path, capsys,
                                                                    monkeypatch):  # noqa: ANN001
    shutil.copytree(finished_run, tmp_path / "r")
    (tmp_path / "r" / name).unlink()
    os.mkfifo(tmp_path / "r" / name)
    check(Case("metrics-fifo", ["metrics", "r"], 2, [f"r/{name}", "named pipe", "not a regular file"]),
          tmp_path, capsys, monkeypatch)


@pytest.mark.parametrize("edit, says", [
    (lambda f: f.assign(time=f["time"] * 2), ["row 1 is at t = 0.002 s", "records t = 0.001 s"]),
    (lambda f: f.assign(time=(f["time"] * 1000).round().astype("int64")), ["of type int64", "floating-point"]),
    (lambda f: f.assign(time=f["time"] + 0.5), ["row 0 is at t = 0.5 s"]),
    (lambda f: f.iloc[::2], ["row 1 is at t = 0.002 s"]),
    (lambda f: f.iloc[:-1], ["3000 rows", "status ok", "records 3001"]),
    (lambda f: f.assign(time=f["time"].where(f.index < len(f) - 1, 3.5)), ["last row is at t = 3.5 s"]),
], ids=["time-doubled", "time-in-milliseconds", "time-shifted", "every-other-row", "last-row-dropped",
        "last-row-past-stop"])
def test_metrics_refuses_a_series_that_does_not_fit_its_config(edit, says, finished_run, tmp_path, capsys,
                                                               monkeypatch):  # noqa: ANN001
    import pandas as pd

    shutil.copytree(finished_run, tmp_path / "r")
    series = tmp_path / "r" / "timeseries.parquet"
    edit(pd.read_parquet(series)).to_parquet(series, index=False)
    check(Case("metrics-series", ["metrics", "r"], 2, ["r/timeseries.parquet", "config.yaml", *says]),
          tmp_path, capsys, monkeypatch)
