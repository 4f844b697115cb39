"""An SSD's declarations checked against the FMUs it runs.

cosim takes every variable from the FMU: what an SSD says of one (a connector's kind, type and
unit, the unit a parameter value is given in) must be what the FMU declares, or the package
describes another system than the one that would run. A unit is the FMU's when it has the same
name or the same definition; cosim converts none. A unit given for a variable the FMU declares
without one is read as given, with a notice.

Every parameter value of every binding, the component's own and the system's, passes the checks of
a run configuration's parameter value, whichever binding wins: the others are what ecospy and
libcosim apply, so a package whose losing binding holds a bad value runs the FMU with it there.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from orchestrator.errors import InputError, did_you_mean, shown
from orchestrator.fmu.archive import UnpackedFmu, unpack
from orchestrator.ssp.convert import parameter_value, unit_definition
from orchestrator.ssp.model import Component, Connector, Parameter, ParameterBinding
from orchestrator.ssp.read import Package
from orchestrator.system import check_parameter_value

_KIND_OF_CAUSALITY = {c: c for c in ("input", "output", "parameter", "calculatedParameter")}
_CONNECTOR_TYPES = {"Real": ("Real",), "Integer": ("Integer",), "Boolean": ("Boolean",), "String": ("String",),
                    "Enumeration": ("Enumeration", "Integer")}  # FMU type -> connector types that are it
# FMU type -> the ssv: element of a value of it (FMI 2.0 sets an Enumeration as an Integer)
_VALUE_TYPES = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean", "String": "String"}


def _fmu_unit(variable: Any) -> str | None:  # noqa: ANN401 (fmpy ScalarVariable)
    return variable.unit or getattr(variable.declaredType, "unit", None)


def _same_unit(given: str, declared: str) -> bool:
    if given == declared:
        return True
    a, b = unit_definition(given), unit_definition(declared)
    return a is not None and b is not None and (a.exponents, a.factor, a.offset) == (b.exponents, b.factor, b.offset)


def _as_written(value: Any) -> Any:  # noqa: ANN401
    """A parameter value as an .ssv writes it: a Boolean as 'true' or 'false'."""
    return ("true" if value else "false") if isinstance(value, bool) else value


class _Checker:
    """The checks of one package; `fmus` maps a component to the FMU file it runs."""

    def __init__(self, package: Package, fmus: dict[str, Path]) -> None:
        self.package, self.fmus = package, fmus
        self.label = f"{package.path}: {package.ssd_name}"

    def unpacked(self, component: str) -> UnpackedFmu | None:
        """The component's FMU; None when it cannot be unpacked (building the system says why)."""
        fmu = self.fmus.get(component)
        try:
            return unpack(fmu) if fmu is not None else None
        except InputError:
            return None

    def variables(self, component: str) -> dict[str, Any] | None:
        """The FMU's variables by name; None when it cannot be unpacked."""
        fmu = self.unpacked(component)
        return fmu.variables if fmu is not None else None

    def connector(self, component: Component, connector: Connector, variables: dict[str, Any]) -> None:
        at = f" (line {connector.line})" if connector.line else ""
        where = f"{self.label}: Component '{component.name}' Connector '{connector.name}'{at}"
        fmu = self.fmus[component.name].name
        variable = variables.get(connector.name)
        if variable is None:
            raise InputError(f"{where}: {fmu} has no variable '{connector.name}'"
                             f"{did_you_mean(connector.name, variables)}; expected a connector per variable of the FMU")
        expected = _KIND_OF_CAUSALITY.get(variable.causality)
        if connector.kind != expected:
            raise InputError(f"{where}: kind=\"{connector.kind}\", but {fmu} declares '{variable.name}' with causality "
                             f"\"{variable.causality}\"; expected "
                             + (f"kind=\"{expected}\"" if expected else "no connector (an SSD connects inputs, "
                                "outputs and parameters)"))
        if connector.type is not None and connector.type not in _CONNECTOR_TYPES.get(variable.type, (variable.type,)):
            raise InputError(f"{where}: ssc:{connector.type}, but {fmu} declares '{variable.name}' as "
                             f"{variable.type}; expected ssc:{_CONNECTOR_TYPES.get(variable.type, (variable.type,))[-1]}")
        if connector.unit is not None:
            self.unit(where, connector.unit, fmu, variable)

    def parameter(self, where: str, parameter: Parameter, component: str, name: str) -> None:
        """One value of a binding (`where` names it) for the variable `name` of `component`: its unit
        and its ssv type must be the FMU's, and the value must pass a run configuration's checks."""
        fmu = self.unpacked(component)
        if fmu is None:
            return
        at = f" (line {parameter.line})" if parameter.line else ""
        label = f"{self.package.path}: {where}: parameter '{component}.{name}'{at}"
        variable = fmu.variables.get(name)
        if variable is not None and parameter.unit is not None:
            self.unit(label, parameter.unit, fmu.path.name, variable)
        is_parameter = variable is not None and variable.causality == "parameter"
        expected = _VALUE_TYPES.get(variable.type) if is_parameter else None
        if expected is not None and parameter.type != expected:
            given = shown(_as_written(parameter.value))
            raise InputError(f"{label}: ssv:{parameter.type} value {given}, but {fmu.path.name} declares '{name}' "
                             f"as {variable.type}; expected ssv:{expected}")
        check_parameter_value(component, fmu, name, parameter_value(self.package, parameter), label)

    def unit(self, where: str, given: str, fmu: str, variable: Any) -> None:  # noqa: ANN401
        declared = _fmu_unit(variable)
        if declared is None:
            self.package.notices.add("unit-unknown", f"{where}: unit \"{given}\" given, but {fmu} declares no unit "
                                     f"for '{variable.name}'; the value is used as given")
        elif not _same_unit(given, declared):
            raise InputError(f"{where}: unit \"{given}\", but {fmu} declares '{variable.name}' in \"{declared}\"; "
                             f"cosim converts no units: expected \"{declared}\" (give the value in {declared})")

    def bindings(self, bindings: list[ParameterBinding], component: str | None) -> None:
        """Every value of the bindings of `component`, or of the system's (None)."""
        owner = f"Component '{component}'" if component is not None else "System"
        for k, binding in enumerate(bindings):
            where = f"{self.package.ssd_name}: {owner} ParameterBinding {k} ({binding.source or 'inline'})"
            for parameter in binding.parameter_set.parameters:
                full = binding.prefix + parameter.name
                element, name = (component, full) if component is not None else full.partition(".")[::2]
                self.parameter(where, parameter, element, name)


def check_against_fmus(package: Package, fmus: dict[str, Path]) -> None:
    """InputError where the SSD contradicts an FMU it runs (`fmus`: component -> FMU file): a
    connector of no variable of the FMU, or of another causality or type, a unit of a connector
    or parameter value that is not the FMU's, or a parameter value of any binding (whether it wins
    or not) that is not of the variable's type or fails a run configuration's parameter checks. A
    component whose FMU cannot be read is skipped: building the system refuses it, naming why."""
    checker = _Checker(package, fmus)
    for component in package.ssd.system.elements:
        variables = checker.variables(component.name)
        if variables is None:
            continue
        for connector in component.connectors:
            checker.connector(component, connector, variables)
        checker.bindings(component.parameter_bindings, component.name)
    checker.bindings(package.ssd.system.parameter_bindings, None)
