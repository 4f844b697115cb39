"""Read an SSP archive (a zip holding SystemStructure.ssd) into the objects of `ssp.model`.

The archive is someone else's: it is extracted once per process, safely (no absolute paths, `..`
or links, and no more than the unpacked-size limit), into a temporary folder removed at exit.
References to members must be relative and stay inside the package. Every refusal is an
InputError naming the package, the member, the element and, for a value, the attribute and text.
"""

from __future__ import annotations

import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from urllib.parse import unquote, urlparse
from xml.etree import ElementTree as ET

from orchestrator.errors import InputError, did_you_mean
from orchestrator.fmu.archive import extract_once
from orchestrator.ssp.model import (
    FMU_TYPE, SSC_NS, SSD_MEMBER, SSD_NS, SSV_NS, SSV_TYPE, Annotation, Component, Connection, Connector,
    DefaultExperiment, Parameter, ParameterBinding, ParameterSet, System, SystemStructureDescription, Unit,
)

_VALUE_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
SUPPORTED_SSD_VERSIONS = ("1.0",)  # the SSP standard versions whose SSD this reader knows


@dataclass
class Package:
    """An SSP read: its SSD and the folder it was extracted to."""

    path: Path
    directory: Path
    ssd: SystemStructureDescription

    def file(self, uri: str) -> Path:
        """The extracted file a (checked) relative URI of the SSD names."""
        return self.directory / _member_name(uri)


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _extract(path: Path) -> Path:
    if not zipfile.is_zipfile(path):
        raise InputError(f"{path}: not an SSP (not a valid zip archive)")
    return extract_once(path, f"ssp-{path.stem}-")


def _parse_xml(ssp: Path, directory: Path, member: str) -> ET.Element:
    """A member's XML root; expat refuses entity expansion bombs as unreadable XML."""
    file = directory / member
    if not file.is_file():
        raise InputError(f"{ssp}: the package has no {member}")
    try:
        return ET.parse(file).getroot()
    except ET.ParseError as e:
        raise InputError(f"{ssp}: {member} is not readable XML: {e}") from None


def _member_name(uri: str) -> str:
    return unquote(urlparse(uri).path).replace("\\", "/")


def _member(ssp: Path, directory: Path, uri: str, where: str) -> str:
    """A relative URI inside the package -> its member name, checked to exist."""
    parsed = urlparse(uri)
    if parsed.scheme or parsed.netloc:
        raise InputError(f"{ssp}: {where}: source '{uri}' is not a file inside the package "
                         "(only relative references are supported)")
    path = PurePosixPath(_member_name(uri))
    if path.is_absolute() or ".." in path.parts:
        raise InputError(f"{ssp}: {where}: source '{uri}' leaves the package")
    if not (directory / path).is_file():
        raise InputError(f"{ssp}: {where}: '{_member_name(uri)}' is not in the package")
    return str(path)


def _refuse_unsupported(ssp: Path, system: ET.Element) -> None:
    name = system.get("name")
    elements = system.find(_q(SSD_NS, "Elements"))
    for child in (elements if elements is not None else []):
        if child.tag == _q(SSD_NS, "System"):
            raise InputError(f"{ssp}: system '{name}' contains the nested system '{child.get('name')}'; "
                             "nested systems are not supported (flatten the SSD into one system)")
        if child.tag == _q(SSD_NS, "SignalDictionaryReference"):
            raise InputError(f"{ssp}: system '{name}': signal dictionary reference '{child.get('name')}' "
                             "is not supported")
    if system.find(_q(SSD_NS, "SignalDictionaries")) is not None:
        raise InputError(f"{ssp}: system '{name}': signal dictionaries are not supported")


def _parameter(ssp: Path, where: str, parameter: ET.Element) -> Parameter:
    name = parameter.get("name", "")
    for kind in _VALUE_TYPES:
        entry = parameter.find(_q(SSV_NS, kind))
        if entry is None:
            continue
        raw = entry.get("value")
        if raw is None:
            raise InputError(f"{ssp}: {where}: ssv:{kind} has no value")
        try:
            if kind == "Real":
                return Parameter(name, kind, float(raw.replace("INF", "inf")))
            if kind == "Integer":
                return Parameter(name, kind, int(raw))
            if kind == "Boolean":
                if raw.strip() not in ("true", "false", "1", "0"):
                    raise ValueError(raw)
                return Parameter(name, kind, raw.strip() in ("true", "1"))
        except ValueError:
            raise InputError(f"{ssp}: {where}: '{raw}' is not a valid {kind}") from None
        if kind == "String":
            return Parameter(name, kind, raw)
        raise InputError(f"{ssp}: {where}: {kind} parameter values are not supported")
    raise InputError(f"{ssp}: {where}: no value (expected ssv:Real, Integer, Boolean or String)")


@dataclass
class _Binding:
    """A binding whose parameter set is found but whose values are not yet read."""

    prefix: str
    source: str | None
    origin: str  # where the set was read, for messages
    parameter_set: ET.Element

    def read(self, ssp: Path, check_name: Callable[[str, str], None] | None = None) -> ParameterBinding:
        """The binding with its values; `check_name(full name, origin)` may refuse a parameter first."""
        values = ParameterSet(self.parameter_set.get("name", ""), version=self.parameter_set.get("version", "1.0"))
        for parameter in self.parameter_set.iter(_q(SSV_NS, "Parameter")):
            full = self.prefix + parameter.get("name", "")
            if check_name is not None:
                check_name(full, self.origin)
            values.parameters.append(_parameter(ssp, f"{self.origin}: parameter '{full}'", parameter))
        return ParameterBinding(values, self.source, self.prefix)


def _bindings(ssp: Path, directory: Path, element: ET.Element, where: str) -> list[_Binding]:
    """Every parameter binding of `element`, in order, its parameter set found (inline or a member)."""
    found = []
    for k, binding in enumerate(element.findall(f"{_q(SSD_NS, 'ParameterBindings')}/{_q(SSD_NS, 'ParameterBinding')}")):
        label = f"{where} ParameterBinding {k}"
        kind = binding.get("type", SSV_TYPE)
        if kind != SSV_TYPE:
            raise InputError(f"{ssp}: {label}: parameter source type '{kind}' is not supported")
        if binding.get("sourceBase", "SSD") != "SSD":
            raise InputError(f"{ssp}: {label}: sourceBase='{binding.get('sourceBase')}' is not supported")
        if binding.find(_q(SSD_NS, "ParameterMapping")) is not None:
            raise InputError(f"{ssp}: {label}: parameter mappings are not supported")
        source = binding.get("source")
        if source:
            origin = _member(ssp, directory, source, label)
            parameter_set = _parse_xml(ssp, directory, origin)
        else:
            parameter_set = binding.find(f"{_q(SSD_NS, 'ParameterValues')}/{_q(SSV_NS, 'ParameterSet')}")
            origin = f"{SSD_MEMBER} ({label}, inline)"
            if parameter_set is None:
                raise InputError(f"{ssp}: {label}: neither a source nor inline ssv:ParameterSet")
        if parameter_set.tag != _q(SSV_NS, "ParameterSet"):
            raise InputError(f"{ssp}: {origin}: expected an ssv:ParameterSet, found {parameter_set.tag}")
        found.append(_Binding(binding.get("prefix", ""), source or None, origin, parameter_set))
    return found


def _annotations(element: ET.Element) -> list[Annotation]:
    return [Annotation(annotation.get("type", ""), next(iter(annotation), None))
            for annotation in element.findall(f"{_q(SSD_NS, 'Annotations')}/{_q(SSC_NS, 'Annotation')}")]


def _connectors(element: ET.Element) -> list[Connector]:
    """The connectors as declared; cosim takes variables from the FMU, so nothing here is refused."""
    connectors = []
    for connector in element.findall(f"{_q(SSD_NS, 'Connectors')}/{_q(SSD_NS, 'Connector')}"):
        typed = next((child for child in connector if child.tag in {_q(SSC_NS, t) for t in _VALUE_TYPES}), None)
        connectors.append(Connector(connector.get("name", ""), connector.get("kind", ""),
                                    None if typed is None else typed.tag.rsplit("}", 1)[-1],
                                    None if typed is None else typed.get("unit")))
    return connectors


def _components(ssp: Path, directory: Path, system: ET.Element) -> list[Component]:
    components: dict[str, Component] = {}
    for element in system.iterfind(f"{_q(SSD_NS, 'Elements')}/{_q(SSD_NS, 'Component')}"):
        name = element.get("name", "")
        where = f"{SSD_MEMBER}: Component '{name}'"
        if name in components:
            raise InputError(f"{ssp}: {where}: a second component of that name")
        kind = element.get("type", FMU_TYPE)
        if kind != FMU_TYPE:
            raise InputError(f"{ssp}: {where}: type '{kind}' is not supported (only FMUs, {FMU_TYPE})")
        source = element.get("source")
        if not source:
            raise InputError(f"{ssp}: {where}: no source")
        _member(ssp, directory, source, where)
        bindings = [binding.read(ssp) for binding in _bindings(ssp, directory, element, where)]
        components[name] = Component(name, source, _connectors(element), bindings, _annotations(element))
    if not components:
        raise InputError(f"{ssp}: {SSD_MEMBER}: the system has no components")
    return list(components.values())


def _system_bindings(ssp: Path, directory: Path, system: ET.Element, names: list[str]) -> list[ParameterBinding]:
    """The system's own bindings, each parameter named COMPONENT.VARIABLE of a component in `names`."""
    def check_name(full: str, origin: str) -> None:
        element, dot, _ = full.partition(".")
        if not dot or element not in names:
            raise InputError(f"{ssp}: {origin}: parameter '{full}' names no component "
                             f"{did_you_mean(element, names)}; expected COMPONENT.VARIABLE with "
                             f"COMPONENT one of {', '.join(names)}")

    return [binding.read(ssp, check_name) for binding in _bindings(ssp, directory, system, f"{SSD_MEMBER}: System")]


def _attribute_number(ssp: Path, where: str, element: ET.Element, name: str, default: float) -> float:
    """A numeric XML attribute, or InputError naming the element, the attribute and its value."""
    raw = element.get(name)
    if raw is None:
        return default
    try:
        return float(raw)
    except ValueError:
        raise InputError(f"{ssp}: {where}: {name}=\"{raw}\" is not a number") from None


def _connections(ssp: Path, system: ET.Element, names: list[str]) -> list[Connection]:
    connections = []
    for k, connection in enumerate(system.iterfind(f"{_q(SSD_NS, 'Connections')}/{_q(SSD_NS, 'Connection')}")):
        where = f"{SSD_MEMBER}: Connection {k}"
        ends = []
        for side in ("start", "end"):
            element, connector = connection.get(f"{side}Element"), connection.get(f"{side}Connector")
            if element is None:
                raise InputError(f"{ssp}: {where}: {side}Connector '{connector}' is a connector of the system "
                                 "itself; only connections between components are supported")
            if element not in names:
                raise InputError(f"{ssp}: {where}: {side}Element '{element}' is not a component of the "
                                 f"system{did_you_mean(element, names)}; components: {', '.join(names)}")
            if not connector:
                raise InputError(f"{ssp}: {where}: no {side}Connector")
            ends.append((element, connector))
        arrow = f"{'.'.join(ends[0])} -> {'.'.join(ends[1])}"
        for child in connection:
            tag = _local_name(child)
            if tag in _CONNECTION_DECORATIONS:
                continue
            if tag == "LinearTransformation":
                if (_attribute_number(ssp, f"{where}: LinearTransformation", child, "factor", 1.0) != 1.0
                        or _attribute_number(ssp, f"{where}: LinearTransformation", child, "offset", 0.0) != 0.0):
                    raise InputError(f"{ssp}: {where}: {arrow}: linear transformations are not supported")
                continue
            raise InputError(f"{ssp}: {where}: {arrow}: <{_prefixed(child)}> is not supported (cosim passes a "
                             "connection's value unchanged; supported inside ssd:Connection: "
                             f"{', '.join(_CONNECTION_DECORATIONS)} and a LinearTransformation with factor 1 "
                             "and offset 0)")
        connections.append(Connection(*ends[0], *ends[1]))
    return connections


# Children of ssd:Connection that do not change the value passed (drawing and tool data).
_CONNECTION_DECORATIONS = ("ConnectionGeometry", "Annotations")
_PREFIXES = {SSD_NS: "ssd", SSC_NS: "ssc", SSV_NS: "ssv"}


def _local_name(element: ET.Element) -> str:
    return str(element.tag).rsplit("}", 1)[-1]


def _prefixed(element: ET.Element) -> str:
    """'ssc:UnitConversion' for an element of the SSP namespaces, else '{namespace}Name'."""
    namespace = str(element.tag)[1:].split("}", 1)[0] if str(element.tag).startswith("{") else ""
    prefix = _PREFIXES.get(namespace)
    return f"{prefix}:{_local_name(element)}" if prefix else str(element.tag)


def _check_units(ssp: Path, ssd: SystemStructureDescription) -> None:
    """Each connector's unit is one the SSD defines, and the two ends of a connection have the same
    unit (cosim converts nothing; a connection between different units would need it)."""
    defined = {unit.name: unit for unit in ssd.units}
    units: dict[tuple[str, str], str | None] = {}
    for component in ssd.system.elements:
        for connector in component.connectors:
            if connector.unit is not None and connector.unit not in defined:
                raise InputError(
                    f"{ssp}: {SSD_MEMBER}: Component '{component.name}' Connector '{connector.name}': unit "
                    f"\"{connector.unit}\" is not defined in ssd:Units (or not as numbers)"
                    f"{did_you_mean(connector.unit, defined)}; defined: {', '.join(defined) or 'none'}")
            units[(component.name, connector.name)] = connector.unit
    for k, connection in enumerate(ssd.system.connections):
        start = units.get((connection.start_element, connection.start_connector))
        end = units.get((connection.end_element, connection.end_connector))
        if start is not None and end is not None and _in_base_units(defined[start]) != _in_base_units(defined[end]):
            raise InputError(
                f"{ssp}: {SSD_MEMBER}: Connection {k}: {connection.start_element}.{connection.start_connector} "
                f"[{start}] -> {connection.end_element}.{connection.end_connector} [{end}]: the units differ; "
                "unit conversion is not supported (connect connectors of the same unit)")


def _in_base_units(unit: Unit) -> tuple:
    return tuple(sorted(unit.exponents.items())), unit.factor, unit.offset


def _default_experiment(ssp: Path, root: ET.Element) -> DefaultExperiment | None:
    default = root.find(_q(SSD_NS, "DefaultExperiment"))
    if default is None:
        return None
    try:
        start = float(default.get("startTime", "0"))
        stop = float(default.get("stopTime")) if default.get("stopTime") is not None else None
    except ValueError:
        raise InputError(f"{ssp}: {SSD_MEMBER}: DefaultExperiment: startTime/stopTime is not a number") from None
    return DefaultExperiment(start, stop, _annotations(default))


_BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _units(root: ET.Element) -> list[Unit]:
    """The units defined; cosim takes units from the FMUs, so a unit that is not numbers is left out."""
    units = []
    for unit in root.findall(f"{_q(SSD_NS, 'Units')}/{_q(SSC_NS, 'Unit')}"):
        base = unit.find(_q(SSC_NS, "BaseUnit"))
        attributes = base.attrib if base is not None else {}
        try:
            exponents = {name: int(value) for name, value in attributes.items() if name in _BASE_UNITS}
            units.append(Unit(unit.get("name", ""), exponents, float(attributes.get("factor", 1.0)),
                              float(attributes.get("offset", 0.0))))
        except ValueError:
            continue
    return units


def _master_step_size(root: ET.Element) -> float | None:
    """A fixed-step master's stepSize anywhere in the SSD (SSP 1.1 SimulationInformation or a tool's
    annotation), in any namespace; the first that is a number."""
    for node in root.iter():
        if isinstance(node.tag, str) and node.tag.rsplit("}", 1)[-1] == "FixedStepMaster":
            try:
                return float(node.get("stepSize", ""))
            except ValueError:
                continue
    return None


def read_package(path: Path) -> Package:
    """The SSP at `path` extracted and its SSD read; InputError for anything the model cannot hold."""
    directory = _extract(path)
    root = _parse_xml(path, directory, SSD_MEMBER)
    if root.tag != _q(SSD_NS, "SystemStructureDescription"):
        raise InputError(f"{path}: {SSD_MEMBER}: the root element is {root.tag}, expected "
                         f"ssd:SystemStructureDescription ({SSD_NS})")
    version = root.get("version")
    if version not in SUPPORTED_SSD_VERSIONS:
        raise InputError(f"{path}: {SSD_MEMBER}: ssd:SystemStructureDescription version=\"{version}\" is not "
                         f"supported; cosim reads SSP {', '.join(SUPPORTED_SSD_VERSIONS)}" if version is not None else
                         f"{path}: {SSD_MEMBER}: ssd:SystemStructureDescription has no version attribute; "
                         "expected version=\"1.0\"")
    element = root.find(_q(SSD_NS, "System"))
    if element is None:
        raise InputError(f"{path}: {SSD_MEMBER}: no ssd:System")
    _refuse_unsupported(path, element)
    components = _components(path, directory, element)
    names = [component.name for component in components]
    system = System(element.get("name", ""), element.get("description", ""), components,
                    parameter_bindings=_system_bindings(path, directory, element, names))
    system.connections = _connections(path, element, names)
    system.annotations = _annotations(element)
    ssd = SystemStructureDescription(
        root.get("name", ""), system, root.get("version", ""), root.get("generationTool"),
        units=_units(root), default_experiment=_default_experiment(path, root), annotations=_annotations(root),
        master_step_size=_master_step_size(root))
    _check_units(path, ssd)
    return Package(path, directory, ssd)
