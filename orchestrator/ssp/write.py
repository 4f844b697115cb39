"""Write the objects of `ssp.model` as SSD and SSV XML, and as an SSP archive.

The output depends on its input only: elements and attributes in a fixed order, fixed member
times, so the same description gives the same bytes. The archive is written to a temporary file
beside the target and renamed into place, so a failed write changes nothing.
"""

from __future__ import annotations

import copy
import math
import os
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from orchestrator.errors import InputError
from orchestrator.ssp.model import (
    FMU_TYPE, SSC_NS, SSD_MEMBER, SSD_NS, SSV_NS, SSV_TYPE, Annotation, Component, Connector, ParameterBinding,
    ParameterSet, System, SystemStructureDescription, Unit, Enumeration,
)

_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed member times: the same description gives the same package

for _prefix, _uri in (("ssd", SSD_NS), ("ssc", SSC_NS), ("ssv", SSV_NS)):
    ET.register_namespace(_prefix, _uri)


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _xml_double(value: float) -> str:
    if math.isnan(value):
        return "NaN"
    if math.isinf(value):
        return "INF" if value > 0 else "-INF"
    return repr(float(value))


def _xml_value(kind: str, value: float | int | bool | str) -> str:
    if kind == "Real":
        return _xml_double(float(value))
    if kind == "Boolean":
        return "true" if value else "false"
    return str(value)


def _annotations(parent: ET.Element, annotations: list[Annotation]) -> None:
    if not annotations:
        return
    container = ET.SubElement(parent, _q(SSD_NS, "Annotations"))  # ssd:, holding ssc:Annotation
    for annotation in annotations:
        element = ET.SubElement(container, _q(SSC_NS, "Annotation"), {"type": annotation.type})
        if annotation.content is not None:
            element.append(copy.deepcopy(annotation.content))  # indenting must not touch the model


def _parameter_set(parameter_set: ParameterSet) -> ET.Element:
    root = ET.Element(_q(SSV_NS, "ParameterSet"), {"version": parameter_set.version, "name": parameter_set.name})
    parameters = ET.SubElement(root, _q(SSV_NS, "Parameters"))
    for parameter in parameter_set.parameters:
        element = ET.SubElement(parameters, _q(SSV_NS, "Parameter"), {"name": parameter.name})
        ET.SubElement(element, _q(SSV_NS, parameter.type), {"value": _xml_value(parameter.type, parameter.value)})
    return root


def _bindings(parent: ET.Element, bindings: list[ParameterBinding]) -> None:
    if not bindings:
        return
    container = ET.SubElement(parent, _q(SSD_NS, "ParameterBindings"))
    for binding in bindings:
        attributes = {"type": SSV_TYPE}
        if binding.source is not None:
            attributes["source"] = binding.source
        if binding.prefix:
            attributes["prefix"] = binding.prefix
        element = ET.SubElement(container, _q(SSD_NS, "ParameterBinding"), attributes)
        if binding.source is None:
            ET.SubElement(element, _q(SSD_NS, "ParameterValues")).append(_parameter_set(binding.parameter_set))


def _connectors(parent: ET.Element, connectors: list[Connector]) -> None:
    if not connectors:
        return  # an empty ssd:Connectors is not valid SSP
    container = ET.SubElement(parent, _q(SSD_NS, "Connectors"))
    for connector in connectors:
        element = ET.SubElement(container, _q(SSD_NS, "Connector"), {"name": connector.name, "kind": connector.kind})
        if connector.type == "Enumeration":
            ET.SubElement(element, _q(SSC_NS, "Enumeration"), {"name": connector.enumeration or ""})
        elif connector.type is not None:
            ET.SubElement(element, _q(SSC_NS, connector.type),
                          {"unit": connector.unit} if connector.unit and connector.type == "Real" else {})


def _component(parent: ET.Element, component: Component) -> None:
    element = ET.SubElement(parent, _q(SSD_NS, "Component"),
                            {"name": component.name, "type": FMU_TYPE, "source": component.source})
    _connectors(element, component.connectors)
    _bindings(element, component.parameter_bindings)
    _annotations(element, component.annotations)


def _system(parent: ET.Element, system: System) -> None:
    element = ET.SubElement(parent, _q(SSD_NS, "System"), {"name": system.name})
    if system.description:
        element.set("description", system.description)
    _bindings(element, system.parameter_bindings)
    elements = ET.SubElement(element, _q(SSD_NS, "Elements"))
    for component in system.elements:
        _component(elements, component)
    if system.connections:  # an empty ssd:Connections is not valid SSP
        connections = ET.SubElement(element, _q(SSD_NS, "Connections"))
        for connection in system.connections:
            wire = ET.SubElement(connections, _q(SSD_NS, "Connection"), {
                "startElement": connection.start_element, "startConnector": connection.start_connector,
                "endElement": connection.end_element, "endConnector": connection.end_connector})
            if connection.factor != 1.0 or connection.offset != 0.0:
                ET.SubElement(wire, _q(SSC_NS, "LinearTransformation"),
                              {"factor": repr(connection.factor), "offset": repr(connection.offset)})
    _annotations(element, system.annotations)


def _enumerations(parent: ET.Element, enumerations: list[Enumeration]) -> None:
    if not enumerations:
        return
    container = ET.SubElement(parent, _q(SSD_NS, "Enumerations"))
    for enumeration in enumerations:
        element = ET.SubElement(container, _q(SSC_NS, "Enumeration"), {"name": enumeration.name})
        for name, value in enumeration.items:
            ET.SubElement(element, _q(SSC_NS, "Item"), {"name": name, "value": str(value)})


def _units(parent: ET.Element, units: list[Unit]) -> None:
    if not units:
        return
    container = ET.SubElement(parent, _q(SSD_NS, "Units"))
    for unit in units:
        base = {name: str(int(exponent)) for name, exponent in unit.exponents.items()}
        if unit.factor != 1.0:
            base["factor"] = repr(unit.factor)
        if unit.offset != 0.0:
            base["offset"] = repr(unit.offset)
        ET.SubElement(ET.SubElement(container, _q(SSC_NS, "Unit"), {"name": unit.name}), _q(SSC_NS, "BaseUnit"), base)


def _xml(root: ET.Element) -> bytes:
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def ssd_xml(ssd: SystemStructureDescription) -> bytes:
    """The SSD as an indented UTF-8 XML document (SystemStructure.ssd)."""
    attributes = {"version": ssd.version, "name": ssd.name}
    if ssd.generation_tool is not None:
        attributes["generationTool"] = ssd.generation_tool
    root = ET.Element(_q(SSD_NS, "SystemStructureDescription"), attributes)
    _system(root, ssd.system)
    _enumerations(root, ssd.enumerations)
    _units(root, ssd.units)
    experiment = ssd.default_experiment
    if experiment is not None:
        times = {"startTime": _xml_double(experiment.start)}
        if experiment.stop is not None:
            times["stopTime"] = _xml_double(experiment.stop)
        _annotations(ET.SubElement(root, _q(SSD_NS, "DefaultExperiment"), times), experiment.annotations)
    _annotations(root, ssd.annotations)
    return _xml(root)


def ssv_xml(parameter_set: ParameterSet) -> bytes:
    """A parameter set as an indented UTF-8 XML document (an .ssv file)."""
    return _xml(_parameter_set(parameter_set))


def check_target(out: Path, force: bool) -> None:
    """Refuse an SSP target that is misnamed, in a missing folder, a link, or there without `force`."""
    if out.suffix.lower() != ".ssp":
        raise InputError(f"{out}: an SSP file name ends in .ssp")
    if not out.parent.is_dir():
        raise InputError(f"{out}: folder {out.parent} does not exist")
    if out.is_symlink():
        raise InputError(f"{out}: is a symbolic link; give the file itself")
    if out.exists() and not force:
        raise InputError(f"{out}: exists; choose another name or pass --force to replace it")
    if out.exists() and not out.is_file():
        raise InputError(f"{out}: exists and is not a file")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_package(out: Path, ssd: SystemStructureDescription, resources: list[tuple[str, Path]]) -> Path:
    """Write `out` (checked with `check_target`) as an SSP: the SSD, the parameter sets its bindings
    name as `source`, then `resources` (package member, file) in their order."""
    bindings = ssd.system.parameter_bindings + [b for c in ssd.system.elements for b in c.parameter_bindings]
    members: list[tuple[str, bytes | Path]] = [(SSD_MEMBER, ssd_xml(ssd))]
    members += [(b.source, ssv_xml(b.parameter_set)) for b in bindings if b.source is not None]
    members += resources
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    except OSError as e:
        raise InputError(f"{out}: cannot write in {out.parent} ({e.strerror})") from None
    os.close(handle)
    os.chmod(temporary, 0o644 & ~_umask())
    try:
        with zipfile.ZipFile(temporary, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            for name, content in members:
                info = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                zf.writestr(info, content if isinstance(content, bytes) else content.read_bytes())
        os.replace(temporary, out)
    except OSError as e:
        Path(temporary).unlink(missing_ok=True)
        raise InputError(f"{out}: cannot write ({e.strerror}); nothing changed") from None
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return out
