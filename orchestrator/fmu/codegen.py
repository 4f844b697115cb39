"""Generate an FMU's `modelDescription.xml` and its C variable table from its variable table.

Both come from the same `ModelTable`, so a variable's name, index, causality, start value and range
are written once (in `model.yaml`) and cannot drift between the XML and the binary.
"""

from __future__ import annotations

import hashlib
import json
import math
import uuid
from xml.sax.saxutils import quoteattr

from orchestrator import __version__
from orchestrator.fmu.model_table import ModelTable, TableVariable, allowed_note

LOG_CATEGORIES = ("logEvents", "logStatusError")


def model_guid(table: ModelTable) -> str:
    """A GUID derived from the table, so the same table always gives the same GUID."""
    payload = json.dumps(
        [table.name, table.version, table.model_exchange,
         [{k: x for k, x in vars(v).items() if k != "items" or x is not None} for v in table.variables]],
        sort_keys=True,
        default=str,
    )
    digest = hashlib.sha256(payload.encode()).hexdigest()
    return "{" + str(uuid.UUID(digest[:32])) + "}"


def _number(value: float) -> str:
    return repr(float(value)) if math.isfinite(value) else ("INF" if value > 0 else "-INF")


def _initial(v: TableVariable) -> str | None:
    """The FMI `initial` attribute this project uses (None: leave the FMI default)."""
    if v.causality in ("output", "calculatedParameter") or v.state or v.derivative_of:
        return "calculated"
    if v.causality == "local" and v.start is not None:
        return "exact"
    return None


def _type_element(v: TableVariable, index_of_name: dict[str, int]) -> str:
    attrs = []
    if v.type == "Real" and v.unit:
        attrs.append(f"unit={quoteattr(v.unit)}")
    if v.derivative_of:
        attrs.append(f'derivative="{index_of_name[v.derivative_of]}"')
    if v.start is not None and _initial(v) != "calculated":
        if v.type == "Boolean":
            attrs.append(f'start="{str(v.start).lower()}"')
        elif v.type == "Real":
            attrs.append(f'start="{_number(v.start)}"')
        else:
            attrs.append(f"start={quoteattr(str(v.start))}")
    if v.min is not None and v.type in ("Real", "Integer"):
        attrs.append(f'min="{_number(v.min) if v.type == "Real" else int(v.min)}"')
    if v.max is not None and v.type in ("Real", "Integer"):
        attrs.append(f'max="{_number(v.max) if v.type == "Real" else int(v.max)}"')
    if v.items:
        attrs.insert(0, f"declaredType={quoteattr(_enumeration_name(v))}")
        return f"<Enumeration {' '.join(attrs)}/>"
    return f"<{v.type} {' '.join(attrs)}/>" if attrs else f"<{v.type}/>"


def _enumeration_name(v: TableVariable) -> str:
    return f"{v.name}Type"


def _type_definitions(table: ModelTable) -> list[str]:
    """The SimpleType of each Enumeration variable: its items, valued 1, 2, ..."""
    enumerations = [v for v in table.variables if v.items]
    if not enumerations:
        return []
    lines = ["  <TypeDefinitions>"]
    for v in enumerations:
        lines += [f"    <SimpleType name={quoteattr(_enumeration_name(v))}>", "      <Enumeration>"]
        lines += [f"        <Item name={quoteattr(item)} value=\"{k}\"/>" for k, item in enumerate(v.items, start=1)]
        lines += ["      </Enumeration>", "    </SimpleType>"]
    return [*lines, "  </TypeDefinitions>"]


def model_description_xml(table: ModelTable, source_files: list[str]) -> str:
    """The FMI 2.0 model description of `table`; `source_files` are the names in `sources/`."""
    index_of_name = {v.name: k + 1 for k, v in enumerate(table.variables)}
    sources = "".join(f'\n      <File name={quoteattr(f)}/>' for f in source_files if f.endswith(".c"))
    units = sorted({v.unit for v in table.variables if v.unit})
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<fmiModelDescription",
        '  fmiVersion="2.0"',
        f"  modelName={quoteattr(table.name)}",
        f"  guid={quoteattr(model_guid(table))}",
        f"  description={quoteattr(table.description)}",
        f"  version={quoteattr(table.version)}",
        f'  generationTool="forestry-cosim {__version__}"',
        '  variableNamingConvention="flat"',
        '  numberOfEventIndicators="0">',
    ]
    if table.model_exchange:
        lines += [
            f"  <ModelExchange modelIdentifier={quoteattr(table.name)} "
            'completedIntegratorStepNotNeeded="true" canNotUseMemoryManagementFunctions="true">',
            f"    <SourceFiles>{sources}\n    </SourceFiles>",
            "  </ModelExchange>",
        ]
    lines += [
        f"  <CoSimulation modelIdentifier={quoteattr(table.name)} "
        'canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true">',
        f"    <SourceFiles>{sources}\n    </SourceFiles>",
        "  </CoSimulation>",
        "  <UnitDefinitions>",
        *[f"    <Unit name={quoteattr(u)}/>" for u in units],
        "  </UnitDefinitions>",
        *_type_definitions(table),
        "  <LogCategories>",
        *[f'    <Category name="{c}"/>' for c in LOG_CATEGORIES],
        "  </LogCategories>",
        '  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.001"/>',
        "  <ModelVariables>",
    ]
    for k, v in enumerate(table.variables, start=1):
        attrs = [
            f"name={quoteattr(v.name)}",
            f'valueReference="{v.vr}"',
            f'causality="{v.causality}"',
            f'variability="{v.variability}"',
        ]
        initial = _initial(v)
        if initial:
            attrs.append(f'initial="{initial}"')
        description = v.description
        if v.allowed:
            description += allowed_note(v.allowed)
        if description:
            attrs.append(f"description={quoteattr(description)}")
        lines.append(f"    <!-- {k} --><ScalarVariable {' '.join(attrs)}>")
        lines.append(f"      {_type_element(v, index_of_name)}")
        lines.append("    </ScalarVariable>")
    lines.append("  </ModelVariables>")
    lines += _model_structure(table, index_of_name)
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


def _unknown(index: int, dependencies: list[int] | None) -> str:
    if dependencies is None:
        return f'    <Unknown index="{index}"/>'
    deps = " ".join(str(d) for d in sorted(dependencies))
    kinds = " ".join("dependent" for _ in dependencies)
    return f'    <Unknown index="{index}" dependencies="{deps}" dependenciesKind="{kinds}"/>'


def _model_structure(table: ModelTable, index_of_name: dict[str, int]) -> list[str]:
    outputs = [v for v in table.variables if v.causality == "output"]
    derivatives = [v for v in table.variables if v.derivative_of]
    initial_unknowns = [
        v for v in table.variables
        if v.causality in ("output", "calculatedParameter") or v.state or v.derivative_of
    ]
    lines = ["  <ModelStructure>"]
    if outputs:
        lines.append("    <Outputs>")
        for v in outputs:
            deps = [index_of_name[d] for d in v.depends]
            lines.append("  " + _unknown(index_of_name[v.name], deps))
        lines.append("    </Outputs>")
    if derivatives:
        lines.append("    <Derivatives>")
        lines += ["  " + _unknown(index_of_name[v.name], None) for v in derivatives]
        lines.append("    </Derivatives>")
    if initial_unknowns:
        lines.append("    <InitialUnknowns>")
        lines += ["  " + _unknown(index_of_name[v.name], None) for v in initial_unknowns]
        lines.append("    </InitialUnknowns>")
    lines.append("  </ModelStructure>")
    return lines


# ---- C ------------------------------------------------------------------------------------------

_PREFIX = {"Real": "R", "Integer": "I", "Boolean": "B", "String": "S"}
_COUNT = {"Real": "N_REAL", "Integer": "N_INTEGER", "Boolean": "N_BOOLEAN", "String": "N_STRING"}
_TABLE = {"Real": "model_real_vars", "Integer": "model_integer_vars",
          "Boolean": "model_boolean_vars", "String": "model_string_vars"}
_CAUSALITY = {"parameter": "CAUSALITY_PARAMETER", "calculatedParameter": "CAUSALITY_CALCULATED_PARAMETER",
              "input": "CAUSALITY_INPUT", "output": "CAUSALITY_OUTPUT", "local": "CAUSALITY_LOCAL"}
_VARIABILITY = {"constant": "VARIABILITY_CONSTANT", "fixed": "VARIABILITY_FIXED",
                "tunable": "VARIABILITY_TUNABLE", "discrete": "VARIABILITY_DISCRETE",
                "continuous": "VARIABILITY_CONTINUOUS"}


def _c_string(text: str) -> str:
    return json.dumps(text)  # a JSON string literal is a valid C string literal for ASCII text


def model_vars_header(table: ModelTable) -> str:
    """`model_vars.h`: counts, index macros (R_name, per-wheel R_name(w)) and identity."""
    out = [
        f"/* Generated by orchestrator.fmu.codegen from fmu_src/{table.name}/model.yaml. Do not edit. */",
        "#ifndef MODEL_VARS_H",
        "#define MODEL_VARS_H",
        f"#define MODEL_IDENTIFIER {_c_string(table.name)}",
        f"#define MODEL_GUID {_c_string(model_guid(table))}",
        f"#define MODEL_HAS_ME {1 if table.model_exchange else 0}",
        f"#define MODEL_HAS_ON_DEMAND {1 if any(v.on_demand for v in table.variables) else 0}",
    ]
    if table.variables_from:  # the model whose variable rows this one takes (model.yaml's variables_from)
        out.append(f"#define MODEL_VARIABLES_FROM {_c_string(table.variables_from)}")
    for type_name in _PREFIX:
        out.append(f"#define {_COUNT[type_name]} {len(table.of_type(type_name))}")
    out.append(f"#define N_STATES {len(table.states)}")
    for type_name, prefix in _PREFIX.items():
        for v in table.of_type(type_name):
            out.append(f"#define {prefix}_{v.c_name} {v.index}")
            if v.wheel == 0:  # NAME_<first wheel>: NAME(w) indexes the per-wheel block
                suffix = len(v.name) - v.name.rindex("_")
                out.append(f"#define {prefix}_{v.c_name[:-suffix]}(w) ({prefix}_{v.c_name} + (w))")
    out.append("#endif")
    return "\n".join(out) + "\n"


def _var_info(v: TableVariable) -> str:
    start = 0.0 if v.start is None or v.type == "String" else float(v.start)
    start_string = _c_string(str(v.start)) if v.type == "String" and v.start is not None else "NULL"
    allowed = f"allowed_{v.c_name}" if v.allowed else "NULL"
    return (
        f"    {{{_c_string(v.name)}, {_CAUSALITY[v.causality]}, {_VARIABILITY[v.variability]}, "
        f"{_number(start).replace('INF', 'INFINITY')}, {start_string}, "
        f"{int(v.min is not None)}, {int(v.max is not None)}, "
        f"{_number(v.min if v.min is not None else 0.0)}, {_number(v.max if v.max is not None else 0.0)}, "
        f"{allowed}, {int(v.on_demand)}}},"
    )


def model_vars_source(table: ModelTable) -> str:
    """`model_vars.c`: the variable table the FMI layer checks every get/set against."""
    out = [
        f"/* Generated by orchestrator.fmu.codegen from fmu_src/{table.name}/model.yaml. Do not edit. */",
        "#include <math.h>",
        "#include <stddef.h>",
        '#include "model.h"',
        "",
    ]
    for v in table.variables:
        if v.allowed:
            choices = ", ".join(_c_string(a) for a in v.allowed)
            out.append(f"static const char *const allowed_{v.c_name}[] = {{{choices}, NULL}};")
    for type_name in _PREFIX:
        rows = table.of_type(type_name)
        out.append(f"const VarInfo {_TABLE[type_name]}[{max(len(rows), 1)}] = {{")
        out += [_var_info(v) for v in rows] or ['    {"", CAUSALITY_LOCAL, VARIABILITY_CONSTANT, 0.0, NULL, 0, 0, 0.0, 0.0, NULL, 0},']
        out.append("};")
    reals = table.of_type("Real")
    plain = [int(v.causality == "input" and v.variability != "constant" and v.min is None and v.max is None)
             for v in reals] or [0]
    out.append(f"const unsigned char model_real_plain_input[{len(plain)}] = {{{', '.join(map(str, plain))}}};")
    by_name = table.by_name()
    states = [v.index for v in table.states] or [0]
    ders = [by_name[f"der({v.name})"].index for v in table.states] or [0]
    out.append(f"const int model_state_index[{len(states)}] = {{{', '.join(map(str, states))}}};")
    out.append(f"const int model_derivative_index[{len(ders)}] = {{{', '.join(map(str, ders))}}};")
    return "\n".join(out) + "\n"
