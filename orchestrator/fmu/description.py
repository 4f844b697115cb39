"""Read an FMU's modelDescription.xml and refuse what would make a run wrong, not only fail.

fmpy reads the description (and checks it against the FMI 2.0 schema); before it, the root element,
`fmiVersion`, every `modelIdentifier` (a C identifier: it names the shared library loaded from
`binaries/`, so a path there would load code from outside the FMU) and the ModelStructure indices
are checked here (fmpy would fail on them with a bare Python error, or read index 0 as the last
variable); after it, the variables' consistency: a
declared range with min > max, and an alias set (variables of one type sharing a value reference)
that two inputs or parameters would both set, or whose input an output would echo. Every refusal is
an InputError naming the FMU, the element or variable, its line, the value and what was expected.
"""

from __future__ import annotations

import re
from pathlib import Path

from fmpy import read_model_description
from fmpy.model_description import ModelDescription, ValidationError
from lxml import etree

from orchestrator.errors import InputError, reading
from orchestrator.fmu.binaries import shared_library_suffix

MEMBER = "modelDescription.xml"
_SETTABLE = ("input", "parameter")
_RANGED_TYPES = ("Real", "Integer", "Enumeration")
_INTERFACES = ("CoSimulation", "ModelExchange")
_C_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
MAX_FILE_NAME_BYTES = 255  # a file name's length on Linux and macOS (NAME_MAX)
SHOWN_CHARACTERS = 60  # of a bad value in a message


def co_simulation_identifier(directory: Path, fmu: Path) -> str:
    """The modelIdentifier of the CoSimulation interface of the FMU unpacked in `directory`, which
    names its shared library; `fmu` names it in errors. The root element and the interfaces are
    checked, not the variables, so the binary can be found (or the FMU refused) before fmpy reads the
    description: InputError unless it is FMI 2.0, every interface's modelIdentifier is a C
    identifier, and there is one CoSimulation interface."""
    with reading(f"{fmu}: {MEMBER}"):
        root = _parse(directory / MEMBER, fmu)
    _check_root(root, fmu)
    _check_model_identifiers(root, fmu)
    interfaces = root.findall("CoSimulation")
    if not interfaces:
        raise InputError(f"{fmu}: offers no Co-Simulation interface (no <CoSimulation> in {MEMBER}); cosim "
                         "runs FMI 2.0 co-simulation FMUs")
    if len(interfaces) > 1:
        raise InputError(f"{fmu}: {MEMBER}: {len(interfaces)} <CoSimulation> elements (lines "
                         f"{', '.join(str(e.sourceline) for e in interfaces)}); expected one")
    return interfaces[0].get("modelIdentifier")


def _shown(value: str) -> str:
    """`value` as a message shows it: at most SHOWN_CHARACTERS, then how long it is."""
    if len(value) <= SHOWN_CHARACTERS:
        return value
    return f"{value[:SHOWN_CHARACTERS]}... ({len(value)} characters)"


def _check_model_identifiers(root: etree._Element, fmu: Path) -> None:
    """Each CoSimulation and ModelExchange modelIdentifier is a C identifier (FMI 2.0 requires it),
    short enough that `<modelIdentifier>.so` (.dylib, .dll) is a file name."""
    library_suffix = shared_library_suffix()
    for interface in _INTERFACES:
        for element in root.iterfind(interface):
            where = f"{fmu}: {MEMBER}: <{interface}> (line {element.sourceline})"
            identifier = element.get("modelIdentifier")
            if identifier is None:
                raise InputError(f"{where} has no modelIdentifier attribute; expected a C identifier, the "
                                 "name of the FMU's binary")
            if not _C_IDENTIFIER.fullmatch(identifier):
                raise InputError(f"{where}: modelIdentifier=\"{_shown(identifier)}\" is not a C identifier; "
                                 "expected letters, digits and '_', not starting with a digit (it names the "
                                 f"binary binaries/<platform>/<modelIdentifier>{library_suffix} inside the FMU)")
            if len(identifier) + len(library_suffix) > MAX_FILE_NAME_BYTES:
                raise InputError(f"{where}: modelIdentifier=\"{_shown(identifier)}\" is too long to name "
                                 f"a file; expected at most {MAX_FILE_NAME_BYTES - len(library_suffix)} "
                                 "characters")


def read_description(directory: Path, fmu: Path) -> ModelDescription:
    """The model description of the FMU unpacked in `directory`; `fmu` names it in errors."""
    with reading(f"{fmu}: {MEMBER}"):
        return _read_description(directory, fmu)


def _read_description(directory: Path, fmu: Path) -> ModelDescription:
    root = _parse(directory / MEMBER, fmu)
    _check_root(root, fmu)
    _check_model_identifiers(root, fmu)
    _check_model_structure(root, fmu)
    try:
        description = read_model_description(str(directory))
    except ValidationError as e:
        raise InputError(f"{fmu}: {MEMBER} does not follow the FMI 2.0 schema: {'; '.join(e.problems[:3])}"
                         + (f" (and {len(e.problems) - 3} more)" if len(e.problems) > 3 else "")) from None
    except Exception as e:  # fmpy raises plain exceptions, with the variable and line, for what it checks
        raise InputError(f"{fmu}: {MEMBER}: {e}") from None
    problems = consistency_problems(description)
    if problems:
        raise InputError(f"{fmu}: {MEMBER}: {'; '.join(problems[:3])}"
                         + (f" (and {len(problems) - 3} more)" if len(problems) > 3 else ""))
    return description


def _parse(xml: Path, fmu: Path) -> etree._Element:
    if not xml.is_file():
        raise InputError(f"{fmu}: the archive has no {MEMBER}; expected an FMU (FMI 2.0)")
    parser = etree.XMLParser(resolve_entities=False, no_network=True)
    try:
        return etree.parse(str(xml), parser).getroot()
    except etree.XMLSyntaxError as e:
        raise InputError(f"{fmu}: {MEMBER} is not well-formed XML: {e}") from None


def _check_root(root: etree._Element, fmu: Path) -> None:
    if root.tag != "fmiModelDescription":
        raise InputError(f"{fmu}: {MEMBER}: the root element is <{root.tag}>, expected <fmiModelDescription>")
    version = root.get("fmiVersion")
    if version is None:
        raise InputError(f"{fmu}: {MEMBER}: <fmiModelDescription> has no fmiVersion attribute; "
                         "expected fmiVersion=\"2.0\"")
    if version != "2.0":
        raise InputError(f"{fmu}: an FMI {version} FMU (fmiVersion=\"{version}\"); cosim runs FMI 2.0 "
                         "co-simulation FMUs (export it as FMI 2.0)")


def _check_model_structure(root: etree._Element, fmu: Path) -> None:
    """Every ModelStructure index and dependency is a variable's 1-based position."""
    count = len(root.findall("ModelVariables/ScalarVariable"))
    for unknown in root.iterfind("ModelStructure/*/Unknown"):
        for attribute in ("index", "dependencies"):
            for text in (unknown.get(attribute) or "").split():
                if text.isdigit() and not 1 <= int(text) <= count:
                    where = f"ModelStructure/{unknown.getparent().tag}/Unknown (line {unknown.sourceline})"
                    raise InputError(f"{fmu}: {MEMBER}: {where}: {attribute}=\"{unknown.get(attribute)}\" "
                                     f"refers to variable {text}; expected 1 to {count} (the ScalarVariables "
                                     "in order)")


def consistency_problems(description: ModelDescription) -> list[str]:
    """What in the variables' declarations cannot be right, each naming the variable and its line."""
    problems = []
    for variable in description.modelVariables:
        if variable.type in _RANGED_TYPES and variable.min is not None and variable.max is not None:
            try:
                low, high = float(variable.min), float(variable.max)
            except ValueError:
                continue  # the schema check names a non-number
            if low > high:
                problems.append(f"variable '{variable.name}' (line {variable.sourceline}) declares "
                                f"min={variable.min} > max={variable.max}; expected min <= max")
    aliases: dict[tuple[str, int], list] = {}
    for variable in description.modelVariables:
        aliases.setdefault((variable.type, variable.valueReference), []).append(variable)
    for (kind, reference), members in aliases.items():
        settable = [v for v in members if v.causality in _SETTABLE]
        outputs = [v for v in members if v.causality == "output"]
        if len(settable) > 1 or (settable and outputs):
            first, second = (settable + outputs)[:2]
            problems.append(f"variables '{first.name}' (line {first.sourceline}, {first.causality}) and "
                            f"'{second.name}' (line {second.sourceline}, {second.causality}) share the "
                            f"{kind} valueReference {reference}; each input and parameter needs its own")
    return problems


def enumeration_items(variable) -> dict[str, int]:  # noqa: ANN001 (fmpy ScalarVariable)
    """The items of an Enumeration variable's type, name -> value ({} for another variable)."""
    return {item.name: int(item.value) for item in getattr(variable.declaredType, "items", None) or []}


def items_text(items: dict[str, int]) -> str:
    """'low=1, mid=2, high=3'."""
    return ", ".join(f"{name}={value}" for name, value in items.items())
