"""The FMU inputs an input file drives (`inputs: {file: ...}`): each column of the file resolved to
a component's input, checked before any FMU is instantiated.

A Real input of continuous variability is interpolated linearly between the file's samples, any
other (a discrete or tunable Real, an Integer, Enumeration or Boolean) held from sample to sample:
fmpy's convention for `input=`. An Integer or Enumeration column holds whole numbers, a Boolean
column 0 and 1; a String input cannot be driven from a table of numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from orchestrator.config.input_file import InputTable
from orchestrator.errors import InputError, did_you_mean
from orchestrator.fmu.description import enumeration_items, items_text


@dataclass(frozen=True)
class DrivenInput:
    """One column of the input file and the input it drives."""

    component: int
    name: str  # component.variable, the column's name
    vr: int
    column: int  # in InputTable.values
    linear: bool  # interpolated linearly (else held)
    kind: str = "Real"  # the fmi2 type set: Real, Integer (also for an Enumeration) or Boolean


_KIND = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean"}
_INT32 = (-2**31, 2**31 - 1)


def _check_values(table: InputTable, column: int, variable: Any, label: str) -> None:  # noqa: ANN401
    """InputError unless the column's values are ones the input's type can take (an Enumeration's:
    its items)."""
    values, variable_type = table.values[:, column], variable.type
    if variable_type == "Boolean":
        bad = ~np.isin(values, (0.0, 1.0))
        expected = "0 or 1 (a Boolean input)"
    elif variable_type in ("Integer", "Enumeration"):
        bad = (values != np.round(values)) | (values < _INT32[0]) | (values > _INT32[1])
        expected = f"whole numbers within fmi2Integer's range (an {variable_type} input)"
    else:
        return
    items = enumeration_items(variable)
    if variable_type == "Enumeration" and items and not bad.any():
        bad = ~np.isin(values, list(items.values()))
        expected = f"an item of {variable.declaredType.name} ({items_text(items)})"
    if bad.any():
        row = int(np.argmax(bad))
        raise InputError(f"{label}: {float(values[row])!r} at t = {table.time[row]:.6g} s; expected {expected}")


def driven_inputs(table: InputTable, components: list, connected: set[str], where: str) -> list[DrivenInput]:  # noqa: ANN001
    """The inputs the columns of `table` drive; InputError for a column that names no Real input of a
    component of the system (the nearest name suggested) or an input a connection feeds too (`connected`:
    the connected inputs' names); `where` names the configuration key of the file."""
    index = {c.name: k for k, c in enumerate(components)}
    driven = []
    for column, name in enumerate(table.columns):
        component_name, _, variable_name = name.partition(".")
        label = f"{where}: {table.path}: column '{name}'"
        if component_name not in index:
            raise InputError(f"{label}: unknown component '{component_name}'{did_you_mean(component_name, index)}; "
                             f"components: {', '.join(index)}")
        component = components[index[component_name]]
        inputs = [v.name for v in component.fmu.description.modelVariables if v.causality == "input"]
        variable = component.fmu.variables.get(variable_name)
        if variable is None or variable.causality != "input":
            what = f"'{variable_name}' is not an input (causality {variable.causality})" if variable is not None else \
                f"has no input '{variable_name}'"
            raise InputError(f"{label}: {component_name} ({component.fmu.path.name}) {what}"
                             f"{did_you_mean(variable_name, inputs)}; its inputs: {', '.join(inputs) or 'none'}")
        if variable.type not in _KIND:
            raise InputError(f"{label}: {name} is a {variable.type} input; an input file (numbers) drives Real, "
                             "Integer, Enumeration and Boolean inputs")
        if name in connected:
            raise InputError(f"{label}: {name} is fed by a connection too; an input takes one source")
        _check_values(table, column, variable, label)
        kind = _KIND[variable.type]
        driven.append(DrivenInput(index[component_name], name, variable.valueReference, column,
                                  kind == "Real" and variable.variability == "continuous", kind))
    return driven
