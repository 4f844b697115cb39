"""An SSD's declarations checked against the FMUs it runs.

cosim takes every variable from the FMU: what an SSD says of one (a connector's kind, type and
unit, the unit a parameter value is given in) must be what the FMU declares, or the package
describes another system than the one that would run. A unit is the FMU's when it has the same
name or the same definition; cosim converts none. A unit given for a variable the FMU declares
without one is read as given, with a notice.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from orchestrator.errors import InputError, did_you_mean
from orchestrator.fmu.archive import unpack
from orchestrator.ssp.convert import unit_definition
from orchestrator.ssp.model import Component, Connector, Parameter, ParameterBinding
from orchestrator.ssp.read import Package

_KIND_OF_CAUSALITY = {c: c for c in ("input", "output", "parameter", "calculatedParameter")}
_CONNECTOR_TYPES = {"Real": ("Real",), "Integer": ("Integer",), "Boolean": ("Boolean",), "String": ("String",),
                    "Enumeration": ("Enumeration", "Integer")}  # FMU type -> connector types that are it


def _fmu_unit(variable: Any) -> str | None:  # noqa: ANN401 (fmpy ScalarVariable)
    return variable.unit or getattr(variable.declaredType, "unit", None)


def _same_unit(given: str, declared: str) -> bool:
    if given == declared:
        return True
    a, b = unit_definition(given), unit_definition(declared)
    return a is not None and b is not None and (a.exponents, a.factor, a.offset) == (b.exponents, b.factor, b.offset)


class _Checker:
    """The checks of one package; `fmus` maps a component to the FMU file it runs."""

    def __init__(self, package: Package, fmus: dict[str, Path]) -> None:
        self.package, self.fmus = package, fmus
        self.label = f"{package.path}: {package.ssd_name}"

    def variables(self, component: str) -> dict[str, Any] | None:
        """The FMU's variables by name; None when it cannot be unpacked (building the system says why)."""
        fmu = self.fmus.get(component)
        try:
            return unpack(fmu).variables if fmu is not None else None
        except InputError:
            return None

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
        variables = self.variables(component)
        variable = None if variables is None else variables.get(name)
        if parameter.unit is None or variable is None:
            return  # an unknown parameter is refused with the run configuration's checks
        at = f" (line {parameter.line})" if parameter.line else ""
        self.unit(f"{self.package.path}: {where}: parameter '{component}.{name}'{at}", parameter.unit,
                  self.fmus[component].name, variable)

    def unit(self, where: str, given: str, fmu: str, variable: Any) -> None:  # noqa: ANN401
        declared = _fmu_unit(variable)
        if declared is None:
            self.package.notices.add("unit-unknown", f"{where}: unit \"{given}\" given, but {fmu} declares no unit "
                                     f"for '{variable.name}'; the value is used as given")
        elif not _same_unit(given, declared):
            raise InputError(f"{where}: unit \"{given}\", but {fmu} declares '{variable.name}' in \"{declared}\"; "
                             f"cosim converts no units: expected \"{declared}\" (give the value in {declared})")

    def bindings(self, bindings: list[ParameterBinding], component: str | None) -> None:
        for binding in bindings:
            where = binding.source or f"{self.package.ssd_name} (inline)"
            for parameter in binding.parameter_set.parameters:
                full = binding.prefix + parameter.name
                element, name = (component, full) if component is not None else full.partition(".")[::2]
                self.parameter(where, parameter, element, name)


def check_against_fmus(package: Package, fmus: dict[str, Path]) -> None:
    """InputError where the SSD contradicts an FMU it runs (`fmus`: component -> FMU file): a
    connector of no variable of the FMU, or of another causality or type, or a unit of a connector
    or parameter value that is not the FMU's. A component whose FMU cannot be read is skipped:
    building the system refuses it, naming why."""
    checker = _Checker(package, fmus)
    for component in package.ssd.system.elements:
        variables = checker.variables(component.name)
        if variables is None:
            continue
        for connector in component.connectors:
            checker.connector(component, connector, variables)
        checker.bindings(component.parameter_bindings, component.name)
    checker.bindings(package.ssd.system.parameter_bindings, None)
