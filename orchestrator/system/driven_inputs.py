"""The FMU inputs an input file drives (`inputs: {file: ...}`): each column of the file resolved to
a component's input, checked before any FMU is instantiated.

A Real input of continuous variability is interpolated linearly between the file's samples, any
other (a discrete or tunable Real) held from sample to sample: fmpy's convention for `input=`.
"""

from __future__ import annotations

from dataclasses import dataclass

from orchestrator.config.input_file import InputTable
from orchestrator.errors import InputError, did_you_mean


@dataclass(frozen=True)
class DrivenInput:
    """One column of the input file and the input it drives."""

    component: int
    name: str  # component.variable, the column's name
    vr: int
    column: int  # in InputTable.values
    linear: bool  # interpolated linearly (else held)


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
        if variable.type != "Real":
            raise InputError(f"{label}: {name} is a {variable.type} input; an input file drives Real inputs")
        if name in connected:
            raise InputError(f"{label}: {name} is fed by a connection too; an input takes one source")
        driven.append(DrivenInput(index[component_name], name, variable.valueReference, column,
                                  variable.variability == "continuous"))
    return driven
