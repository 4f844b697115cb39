"""Faults in an SSP's parameter bindings: every binding's value passes the checks of the value that
wins. cosim's exports bind each parameter twice, in the component's own inline binding (which
ecospy and libcosim apply) and in the system's resources/parameters.ssv (which wins in cosim), so a
bad value in the component's binding is refused although cosim itself would run the system's:
exit 2 naming the package, the binding, the parameter and the value, and nothing written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from orchestrator.cli import main
from orchestrator.paths import project_root
from tests.fixture_paths import FIXTURE_FMUS
from tests.test_bad_input import Case, archive_with_member_edited, check

SSD = "SystemStructure.ssd"
SSV = "resources/parameters.ssv"
RUN = ["run", "x.ssp", "--out", "r"]
# a: type_probe (Integer n0, Enumeration shift, Boolean invert, String prefix);
# s: susp_passive (Real k_front in N/m, declared min 0)
PARAMETERS = {"a": {"n0": 2, "shift": 2, "invert": True, "prefix": "p="}, "s": {"k_front": 100000.0}}
COMPONENT_BINDING = {"a": "Component 'a' ParameterBinding 0", "s": "Component 's' ParameterBinding 0"}


@pytest.fixture(scope="module")
def exported(tmp_path_factory, fmus) -> Path:  # noqa: ANN001
    """The package `cosim export-ssp` writes for a type_probe and a susp_passive, their parameters set."""
    folder = tmp_path_factory.mktemp("bindings")
    config = {"components": {"a": {"fmu": str(FIXTURE_FMUS / "type_probe.fmu"), "parameters": PARAMETERS["a"]},
                             "s": {"fmu": str(project_root() / "fmus" / "susp_passive.fmu"),
                                   "parameters": PARAMETERS["s"]}},
              "experiment": {"stop": 0.2, "step": 0.1}, "metrics": {"enabled": False}}
    (folder / "probe.yaml").write_text(yaml.safe_dump(config))
    assert main(["export-ssp", str(folder / "probe.yaml"), str(folder / "x.ssp")]) == 0
    return folder / "x.ssp"


def _value_of(name: str, value: str):  # noqa: ANN202
    """An edit of an SSD or .ssv: its parameter `name` (as that file names it) gets the ssv element `value`."""
    def edit(text: str) -> str:
        pattern = rf'(<ssv:Parameter name="{re.escape(name)}">\s*)<ssv:\w+ value="[^"]*" />'
        edited, count = re.subn(pattern, lambda m: m.group(1) + value, text, count=1)
        assert count == 1, f"no parameter {name} to edit"
        return edited
    return edit


# (id, component, parameter, ssv element, what the message says besides the package and binding)
BAD_VALUES = [
    ("real-nan", "s", "k_front", '<ssv:Real value="NaN" />', ['"NaN"', "not a finite number"]),
    ("real-inf", "s", "k_front", '<ssv:Real value="INF" />', ['"INF"', "not a finite number"]),
    ("real-overflow", "s", "k_front", '<ssv:Real value="1e999" />', ['"1e999"', "not a finite number"]),
    ("real-below-min", "s", "k_front", '<ssv:Real value="-1.0" />', ["-1.0 is outside the declared range", "k_front"]),
    ("integer-for-real", "s", "k_front", '<ssv:Integer value="100000" />',
     ["ssv:Integer value 100000", "declares 'k_front' as Real", "expected ssv:Real"]),
    ("integer-64-bit", "a", "n0", '<ssv:Integer value="99999999999" />',
     ["99999999999 does not fit an FMI Integer"]),
    ("enumeration-not-an-item", "a", "shift", '<ssv:Integer value="-99999999999" />',
     ["-99999999999 is not an item of shiftType (Enumeration parameter; items low=1, mid=2, high=3)"]),
    ("real-for-integer", "a", "n0", '<ssv:Real value="2.0" />',
     ["ssv:Real value 2.0", "declares 'n0' as Integer", "expected ssv:Integer"]),
    ("boolean-for-string", "a", "prefix", '<ssv:Boolean value="true" />',
     ["ssv:Boolean value 'true'", "declares 'prefix' as String", "expected ssv:String"]),
    ("integer-for-boolean", "a", "invert", '<ssv:Integer value="1" />',
     ["ssv:Integer value 1", "declares 'invert' as Boolean", "expected ssv:Boolean"]),
    ("string-names-a-folder", "a", "prefix", '<ssv:String value="/" />', ["'/' is not a regular file"]),
]


@pytest.mark.parametrize("component, name, value, says", [case[1:] for case in BAD_VALUES],
                         ids=[case[0] for case in BAD_VALUES])
def test_a_bad_value_in_the_components_binding_is_refused_though_the_systems_wins(
        component, name, value, says, exported, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    """The system's .ssv still sets the parameter to its good value; the component's own is bad."""
    package = archive_with_member_edited(exported, SSD, _value_of(name, value))
    message = check(Case("component", RUN, 2, ["x.ssp", SSD, COMPONENT_BINDING[component], "inline",
                                               f"{name}' (line ", *says],
                         files={"x.ssp": package}), tmp_path, capsys, monkeypatch)
    assert "over the component's own" not in message  # refused, not merely compared


@pytest.mark.parametrize("component, name, value, says", [case[1:] for case in BAD_VALUES],
                         ids=[case[0] for case in BAD_VALUES])
def test_a_bad_value_in_the_systems_binding_is_refused_naming_its_ssv(
        component, name, value, says, exported, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    package = archive_with_member_edited(exported, SSV, _value_of(f"{component}.{name}", value))
    check(Case("system", RUN, 2, ["x.ssp", SSV, f"parameter '{component}.{name}'", *says],
               files={"x.ssp": package}), tmp_path, capsys, monkeypatch)


def test_a_bad_value_is_refused_when_only_the_components_binding_sets_the_parameter(
        exported, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    without = archive_with_member_edited(exported, SSV, lambda text: re.sub(
        r'<ssv:Parameter name="s.k_front">.*?</ssv:Parameter>', "", text, count=1, flags=re.S))
    (tmp_path / "plain.ssp").write_bytes(without)
    package = archive_with_member_edited(tmp_path / "plain.ssp", SSD,
                                         _value_of("k_front", '<ssv:Real value="-1.0" />'))
    (tmp_path / "plain.ssp").unlink()
    check(Case("only-component", RUN, 2, ["x.ssp", COMPONENT_BINDING["s"], "(inline)", "parameter 's.k_front'",
                                          "-1.0 is outside the declared range"],
               files={"x.ssp": package}), tmp_path, capsys, monkeypatch)


def test_a_bad_value_is_refused_even_when_set_replaces_the_parameter(exported, tmp_path, capsys,
                                                                    monkeypatch):  # noqa: ANN001
    """`--set` changes what cosim runs, not the package other tools run."""
    package = archive_with_member_edited(exported, SSD, _value_of("n0", '<ssv:Integer value="99999999999" />'))
    check(Case("set", [*RUN, "--set", "components.a.parameters.n0=3"], 2,
               ["x.ssp", COMPONENT_BINDING["a"], "parameter 'a.n0'", "99999999999 does not fit an FMI Integer"],
               files={"x.ssp": package}), tmp_path, capsys, monkeypatch)


def test_good_values_that_disagree_run_with_a_warning(exported, tmp_path, capsys, monkeypatch):  # noqa: ANN001
    """Both bindings valid: the system's wins, and the difference is said."""
    (tmp_path / "x.ssp").write_bytes(archive_with_member_edited(exported, SSD, _value_of("n0", '<ssv:Integer value="4" />')))
    monkeypatch.chdir(tmp_path)
    assert main(RUN) == 0
    err = capsys.readouterr().err
    assert "sets a.n0 = 2 over the component's own 4" in err
    assert yaml.safe_load((tmp_path / "r" / "config.yaml").read_text())["components"]["a"]["parameters"]["n0"] == 2
