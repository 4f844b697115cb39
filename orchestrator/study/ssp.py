"""SSP 1.0 System Structure Packages: export a run configuration as one, and run one made elsewhere.

    export_ssp("configs/runs/passive_iso_f.yaml", "passive.ssp")    # cosim export-ssp CONFIG OUT.ssp
    config, loaded = read_ssp("passive.ssp", ["experiment.stop=1"])  # cosim run passive.ssp

The package written by `export_ssp` (a zip) holds

    SystemStructure.ssd        one ssd:System: a Component per FMU, its Connectors, the Connections
                               (wheel `*` expanded), a ParameterBinding to resources/parameters.ssv, and
                               a DefaultExperiment (start/stop) whose annotation of type
                               "org.forestry-cosim.experiment" carries, as JSON, what SSP 1.0 has no
                               place for: step, master algorithm, extrapolation, initialization
                               settings, cross_check, limits, record patterns and decimation, the
                               description and the run's `seed`
    resources/NAME.fmu         the FMU of component NAME
    resources/parameters.ssv   every configured parameter as "component.variable", including the
                               `seed` that `build_system` gives to components with a seed parameter
    resources/files/...        files named by String parameters (e.g. the road's profile CSV), whose
                               value becomes the package-relative path "resources/files/..."

Connectors: every output (Real/Integer/Boolean), every parameter, and the *connected* inputs only.
Unconnected inputs (the body's tire_fx/fy) are left out on purpose: fmpy's SSP simulator sets every
declared input connector each step, and wires an unconnected one to the source of the input listed
before it. It validates against fmpy's bundled SSP 1.0 schemas.

`read_ssp` maps an SSD onto a run configuration (the same dictionary a YAML file gives), so `--set`
works on an SSP as on a YAML file and every later check is the usual one:

- components: `ssd:Component` of type application/x-fmu-sharedlibrary, the FMU extracted from the
  package (relative `source` inside the package only);
- connections: `ssd:Connection` between two components (system connectors, nested systems, signal
  dictionaries, parameter mappings and non-identity transformations are refused with an InputError);
- parameters: every `ssd:ParameterBinding` (component level first, then system level, which takes
  precedence; later bindings override earlier ones; inline or referenced .ssv; `prefix` honoured).
  A system-level name that names no component is an error rather than ignored. A String value that
  is the path of a file inside the package becomes that file's extracted absolute path;
- experiment: start/stop from `ssd:DefaultExperiment` (no stopTime: give `--set experiment.stop=T`);
  the step from our annotation, else from a fixed-step master description if the SSD has one
  (`FixedStepMaster stepSize=...`, SSP 1.1 `SimulationInformation` or an annotation), else 1e-3 s;
  without our annotation, every connected output is recorded and the master is Gauss–Seidel.

The package is extracted once per process (safely: no absolute paths, `..` or links) into a temporary
folder removed at exit.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
import zipfile
from pathlib import Path, PurePosixPath
from typing import Any
from urllib.parse import unquote, urlparse
from xml.etree import ElementTree as ET

from orchestrator.config.loader import LoadedConfig, apply_override
from orchestrator.config.schema import RunConfig, parse_run_config, read_run_config
from orchestrator.errors import InputError, did_you_mean
from orchestrator.fmu.archive import extract_once

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSM_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
COSIM_NS = "https://github.com/forestry-cosim/ssp-annotation/1"
ANNOTATION_TYPE = "org.forestry-cosim.experiment"
FMU_TYPE = "application/x-fmu-sharedlibrary"
SSV_TYPE = "application/x-ssp-parameter-set"
SSD_MEMBER = "SystemStructure.ssd"
SSV_MEMBER = "resources/parameters.ssv"
DEFAULT_STEP = 1e-3  # s, when the SSD says nothing about the communication step
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed member times: the same config gives the same package

for _prefix, _uri in (("ssd", SSD_NS), ("ssc", SSC_NS), ("ssv", SSV_NS), ("cosim", COSIM_NS)):
    ET.register_namespace(_prefix, _uri)


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


# ---- export ------------------------------------------------------------------------------------

_BASE_UNITS = {  # symbol -> SI base exponents
    "kg": {"kg": 1}, "g": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "rad": {"rad": 1}, "A": {"A": 1},
    "K": {"K": 1}, "mol": {"mol": 1}, "cd": {"cd": 1},
    "N": {"kg": 1, "m": 1, "s": -2}, "J": {"kg": 1, "m": 2, "s": -2}, "W": {"kg": 1, "m": 2, "s": -3},
    "Pa": {"kg": 1, "m": -1, "s": -2}, "Hz": {"s": -1},
}
_FACTOR = {"g": 1e-3}


def _base_unit(unit: str) -> dict[str, float] | None:
    """'N.s/m' -> {'kg': 1, 's': -1}; '1' -> {}; None for a symbol we do not know."""
    if unit == "1":
        return {}
    exponents: dict[str, float] = {}
    factor = 1.0
    numerator, _, denominator = unit.partition("/")
    for sign, part in ((1, numerator), (-1, denominator)):
        if not part:
            continue
        for token in part.split("."):
            match = re.fullmatch(r"([A-Za-z]+)(-?\d+)?", token)
            if token == "1" and sign == 1:
                continue
            if not match or match.group(1) not in _BASE_UNITS:
                return None
            power = sign * int(match.group(2) or 1)
            for base, e in _BASE_UNITS[match.group(1)].items():
                exponents[base] = exponents.get(base, 0) + e * power
            factor *= _FACTOR.get(match.group(1), 1.0) ** power
    result: dict[str, float] = {k: v for k, v in exponents.items() if v}
    if factor != 1.0:
        result["factor"] = factor
    return result


def _xml_double(value: float) -> str:
    if math.isnan(value):
        return "NaN"
    if math.isinf(value):
        return "INF" if value > 0 else "-INF"
    return repr(float(value))


def _typed(parent: ET.Element, ns: str, kind: str, value: Any = None, unit: str | None = None) -> None:
    """ssc:Real/Integer/Boolean/String (connector type) or ssv:... (parameter value) under `parent`."""
    attrib: dict[str, str] = {}
    if value is not None:
        if kind == "Real":
            attrib["value"] = _xml_double(float(value))
        elif kind == "Boolean":
            attrib["value"] = "true" if value else "false"
        else:
            attrib["value"] = str(value)
    if unit and kind == "Real":
        attrib["unit"] = unit
    ET.SubElement(parent, _q(ns, kind), attrib)


def _fmu_kind(variable) -> str:  # noqa: ANN001 (fmpy ScalarVariable)
    return "Integer" if variable.type == "Enumeration" else variable.type


def _write_xml(root: ET.Element) -> bytes:
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _annotation(parent: ET.Element, payload: dict) -> None:
    annotations = ET.SubElement(parent, _q(SSD_NS, "Annotations"))  # ssd:, holding ssc:Annotation
    annotation = ET.SubElement(annotations, _q(SSC_NS, "Annotation"), {"type": ANNOTATION_TYPE})
    ET.SubElement(annotation, _q(COSIM_NS, "Experiment")).text = json.dumps(payload, indent=1)


def export_ssp(config_path: str | Path, out_path: str | Path, overrides: list[str] | None = None,
               force: bool = False) -> Path:
    """Write the run configuration `config_path` (with `--set` overrides) as an SSP 1.0 package."""
    from orchestrator.system import build_system  # the system layer sits above config

    config, loaded = read_run_config(str(config_path), overrides)
    system = build_system(config, loaded)  # every FMU, parameter, connection and signal checked
    out = Path(out_path)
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
    experiment = config.experiment

    connected_inputs = {link.target_name for link in system.links}
    units: dict[str, dict[str, float]] = {}
    files: dict[str, Path] = {}  # package member -> file named by a String parameter

    root = ET.Element(_q(SSD_NS, "SystemStructureDescription"),
                      {"version": "1.0", "name": Path(config_path).stem, "generationTool": "forestry-cosim"})
    ssd_system = ET.SubElement(root, _q(SSD_NS, "System"), {"name": "system"})
    if config.description:
        ssd_system.set("description", config.description)
    bindings = ET.SubElement(ssd_system, _q(SSD_NS, "ParameterBindings"))
    ET.SubElement(bindings, _q(SSD_NS, "ParameterBinding"), {"type": SSV_TYPE, "source": SSV_MEMBER})
    elements = ET.SubElement(ssd_system, _q(SSD_NS, "Elements"))
    for component in system.components:
        element = ET.SubElement(elements, _q(SSD_NS, "Component"), {
            "name": component.name, "type": FMU_TYPE, "source": f"resources/{component.name}.fmu"})
        connectors = ET.SubElement(element, _q(SSD_NS, "Connectors"))
        for variable in component.fmu.description.modelVariables:
            causality = variable.causality
            if causality == "input" and f"{component.name}.{variable.name}" not in connected_inputs:
                continue
            if causality not in ("input", "output", "parameter"):
                continue
            kind = _fmu_kind(variable)
            if causality == "output" and kind == "String":
                continue  # no SSP tool we know reads String outputs (fmpy cannot)
            connector = ET.SubElement(connectors, _q(SSD_NS, "Connector"),
                                      {"name": variable.name, "kind": causality})
            unit = variable.unit if kind == "Real" else None
            if unit:
                base = _base_unit(unit)
                if base is None:
                    unit = None  # a symbol we cannot define in ssd:Units: leave the FMU's unit implied
                else:
                    units[unit] = base
            _typed(connector, SSC_NS, kind, unit=unit)
    connections = ET.SubElement(ssd_system, _q(SSD_NS, "Connections"))
    for link in system.links:
        start_element, _, start_connector = link.source_name.partition(".")
        end_element, _, end_connector = link.target_name.partition(".")
        ET.SubElement(connections, _q(SSD_NS, "Connection"), {
            "startElement": start_element, "startConnector": start_connector,
            "endElement": end_element, "endConnector": end_connector})
    if units:
        ssd_units = ET.SubElement(root, _q(SSD_NS, "Units"))
        for name in sorted(units):
            unit_element = ET.SubElement(ssd_units, _q(SSC_NS, "Unit"), {"name": name})
            ET.SubElement(unit_element, _q(SSC_NS, "BaseUnit"),
                          {k: (repr(v) if k == "factor" else str(int(v))) for k, v in units[name].items()})

    seeded = [c.name for c in system.components
              if config.seed is not None and "seed" in c.parameters
              and "seed" not in config.components[c.name].parameters]
    default = ET.SubElement(root, _q(SSD_NS, "DefaultExperiment"),
                            {"startTime": _xml_double(experiment.start), "stopTime": _xml_double(experiment.stop)})
    _annotation(default, {
        "format": 1,
        "description": config.description,
        "seed": config.seed,
        "seeded_components": seeded,
        "experiment": {
            "step": experiment.step, "master": experiment.master, "extrapolation": experiment.extrapolation,
            "init_iterations": experiment.init_iterations, "init_tolerance": experiment.init_tolerance,
            "cross_check": experiment.cross_check,
            "limits": {k: [float(lo), float(hi)] for k, (lo, hi) in experiment.limits.items()},
        },
        "record": {"signals": list(config.record.signals), "decimation": config.record.decimation},
        "metrics": config.metrics.model_dump(mode="json"),
    })

    ssv = ET.Element(_q(SSV_NS, "ParameterSet"), {"version": "1.0", "name": "parameters"})
    parameters = ET.SubElement(ssv, _q(SSV_NS, "Parameters"))
    for component in system.components:
        for name, value in component.parameters.items():
            variable = component.variable(name)
            kind = _fmu_kind(variable)
            if kind == "String" and value and Path(value).is_absolute() and Path(value).is_file():
                member = f"resources/files/{component.name}.{name}/{Path(value).name}"
                files[member] = Path(value)
                value = member
            parameter = ET.SubElement(parameters, _q(SSV_NS, "Parameter"), {"name": f"{component.name}.{name}"})
            _typed(parameter, SSV_NS, kind, value, unit=None)

    members: list[tuple[str, bytes | Path]] = [(SSD_MEMBER, _write_xml(root)), (SSV_MEMBER, _write_xml(ssv))]
    members += [(f"resources/{c.name}.fmu", c.fmu.path) for c in system.components]
    members += sorted(files.items())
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


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# ---- read --------------------------------------------------------------------------------------

def _extract(path: Path) -> Path:
    """The package extracted (once per process) into a temporary folder removed at exit."""
    if not zipfile.is_zipfile(path):
        raise InputError(f"{path}: not an SSP (not a valid zip archive)")
    return extract_once(path, f"ssp-{path.stem}-")


def _parse_xml(ssp: Path, directory: Path, member: str) -> ET.Element:
    file = directory / member
    if not file.is_file():
        raise InputError(f"{ssp}: the package has no {member}")
    try:
        return ET.parse(file).getroot()
    except ET.ParseError as e:
        raise InputError(f"{ssp}: {member} is not readable XML: {e}") from None


def _member(ssp: Path, directory: Path, uri: str, where: str) -> tuple[str, Path]:
    """A relative URI inside the package -> (member name, extracted path)."""
    parsed = urlparse(uri)
    if parsed.scheme or parsed.netloc:
        raise InputError(f"{ssp}: {where}: source '{uri}' is not a file inside the package "
                         "(only relative references are supported)")
    name = unquote(parsed.path).replace("\\", "/")
    path = PurePosixPath(name)
    if path.is_absolute() or ".." in path.parts:
        raise InputError(f"{ssp}: {where}: source '{uri}' leaves the package")
    file = directory / path
    if not file.is_file():
        raise InputError(f"{ssp}: {where}: '{name}' is not in the package")
    return str(path), file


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


def _parameter_value(ssp: Path, where: str, parameter: ET.Element, directory: Path) -> Any:
    for kind in ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary"):
        entry = parameter.find(_q(SSV_NS, kind))
        if entry is None:
            continue
        raw = entry.get("value")
        if raw is None:
            raise InputError(f"{ssp}: {where}: ssv:{kind} has no value")
        try:
            if kind == "Real":
                return float(raw.replace("INF", "inf"))
            if kind == "Integer":
                return int(raw)
            if kind == "Boolean":
                if raw.strip() not in ("true", "false", "1", "0"):
                    raise ValueError(raw)
                return raw.strip() in ("true", "1")
        except ValueError:
            raise InputError(f"{ssp}: {where}: '{raw}' is not a valid {kind}") from None
        if kind == "String":
            inside = PurePosixPath(raw.replace("\\", "/"))
            if raw and not inside.is_absolute() and ".." not in inside.parts and (directory / inside).is_file():
                return str((directory / inside).resolve())
            return raw
        raise InputError(f"{ssp}: {where}: {kind} parameter values are not supported")
    raise InputError(f"{ssp}: {where}: no value (expected ssv:Real, Integer, Boolean or String)")


def _parameter_sets(ssp: Path, directory: Path, element: ET.Element, where: str) -> list[tuple[str, str, ET.Element]]:
    """(prefix, file label, ssv:ParameterSet) for every parameter binding of `element`, in order."""
    sets = []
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
            member, _ = _member(ssp, directory, source, label)
            parameter_set = _parse_xml(ssp, directory, member)
            origin = member
        else:
            parameter_set = binding.find(f"{_q(SSD_NS, 'ParameterValues')}/{_q(SSV_NS, 'ParameterSet')}")
            origin = f"{SSD_MEMBER} ({label}, inline)"
            if parameter_set is None:
                raise InputError(f"{ssp}: {label}: neither a source nor inline ssv:ParameterSet")
        if parameter_set.tag != _q(SSV_NS, "ParameterSet"):
            raise InputError(f"{ssp}: {origin}: expected an ssv:ParameterSet, found {parameter_set.tag}")
        sets.append((binding.get("prefix", ""), origin, parameter_set))
    return sets


def _step_from_ssd(root: ET.Element) -> float | None:
    """A fixed-step master's stepSize anywhere in the SSD (SSP 1.1 SimulationInformation or a tool's
    annotation), in any namespace."""
    for node in root.iter():
        if isinstance(node.tag, str) and node.tag.rsplit("}", 1)[-1] == "FixedStepMaster":
            try:
                return float(node.get("stepSize", ""))
            except ValueError:
                continue
    return None


def _our_annotation(ssp: Path, root: ET.Element) -> dict | None:
    for annotation in root.iter(_q(SSC_NS, "Annotation")):
        if annotation.get("type") != ANNOTATION_TYPE:
            continue
        payload = annotation.find(_q(COSIM_NS, "Experiment"))
        try:
            data = json.loads(payload.text if payload is not None else "")
        except (TypeError, ValueError) as e:
            raise InputError(f"{ssp}: annotation {ANNOTATION_TYPE}: not valid JSON: {e}") from None
        if not isinstance(data, dict):
            raise InputError(f"{ssp}: annotation {ANNOTATION_TYPE}: expected a JSON object")
        for key in ("experiment", "record", "metrics"):
            if not isinstance(data.get(key, {}), dict):
                raise InputError(f"{ssp}: annotation {ANNOTATION_TYPE}: '{key}' is {data[key]!r}; expected an object")
        seeded = data.get("seeded_components", [])
        if not isinstance(seeded, list) or not all(isinstance(name, str) for name in seeded):
            raise InputError(f"{ssp}: annotation {ANNOTATION_TYPE}: 'seeded_components' is {seeded!r}; "
                             "expected a list of component names")
        return data
    return None


def _attribute_number(ssp: Path, where: str, element: ET.Element, name: str, default: float) -> float:
    """A numeric XML attribute, or InputError naming the element, the attribute and its value."""
    raw = element.get(name)
    if raw is None:
        return default
    try:
        return float(raw)
    except ValueError:
        raise InputError(f"{ssp}: {where}: {name}=\"{raw}\" is not a number") from None


def ssp_data(path: Path) -> dict[str, Any]:
    """The run configuration (plain data, as a YAML file would give it) described by an SSP."""
    directory = _extract(path)
    root = _parse_xml(path, directory, SSD_MEMBER)
    if root.tag != _q(SSD_NS, "SystemStructureDescription"):
        raise InputError(f"{path}: {SSD_MEMBER}: the root element is {root.tag}, expected "
                         f"ssd:SystemStructureDescription ({SSD_NS})")
    system = root.find(_q(SSD_NS, "System"))
    if system is None:
        raise InputError(f"{path}: {SSD_MEMBER}: no ssd:System")
    _refuse_unsupported(path, system)

    components: dict[str, dict[str, Any]] = {}
    component_parameters: dict[str, dict[str, Any]] = {}
    for element in system.iterfind(f"{_q(SSD_NS, 'Elements')}/{_q(SSD_NS, 'Component')}"):
        name = element.get("name", "")
        where = f"{SSD_MEMBER}: Component '{name}'"
        if name in components:
            raise InputError(f"{path}: {where}: a second component of that name")
        kind = element.get("type", FMU_TYPE)
        if kind != FMU_TYPE:
            raise InputError(f"{path}: {where}: type '{kind}' is not supported (only FMUs, {FMU_TYPE})")
        source = element.get("source")
        if not source:
            raise InputError(f"{path}: {where}: no source")
        _, fmu = _member(path, directory, source, where)
        components[name] = {"fmu": str(fmu.resolve()), "parameters": {}}
        component_parameters[name] = {}
        for prefix, origin, parameter_set in _parameter_sets(path, directory, element, where):
            for parameter in parameter_set.iter(_q(SSV_NS, "Parameter")):
                full = prefix + parameter.get("name", "")
                component_parameters[name][full] = _parameter_value(path, f"{origin}: parameter '{full}'",
                                                                    parameter, directory)
    if not components:
        raise InputError(f"{path}: {SSD_MEMBER}: the system has no components")
    # system-level bindings come last: they take precedence over the components' own
    for prefix, origin, parameter_set in _parameter_sets(path, directory, system, f"{SSD_MEMBER}: System"):
        for parameter in parameter_set.iter(_q(SSV_NS, "Parameter")):
            full = prefix + parameter.get("name", "")
            element, dot, variable = full.partition(".")
            if not dot or element not in components:
                raise InputError(f"{path}: {origin}: parameter '{full}' names no component "
                                 f"{did_you_mean(element, components)}; expected COMPONENT.VARIABLE with "
                                 f"COMPONENT one of {', '.join(components)}")
            component_parameters[element][variable] = _parameter_value(
                path, f"{origin}: parameter '{full}'", parameter, directory)
    for name, values in component_parameters.items():
        components[name]["parameters"] = values

    connections = []
    sources: list[str] = []
    for k, connection in enumerate(system.iterfind(f"{_q(SSD_NS, 'Connections')}/{_q(SSD_NS, 'Connection')}")):
        where = f"{SSD_MEMBER}: Connection {k}"
        ends = []
        for side in ("start", "end"):
            element, connector = connection.get(f"{side}Element"), connection.get(f"{side}Connector")
            if element is None:
                raise InputError(f"{path}: {where}: {side}Connector '{connector}' is a connector of the system "
                                 "itself; only connections between components are supported")
            if element not in components:
                raise InputError(f"{path}: {where}: {side}Element '{element}' is not a component of the "
                                 f"system{did_you_mean(element, components)}; components: {', '.join(components)}")
            if not connector:
                raise InputError(f"{path}: {where}: no {side}Connector")
            ends.append(f"{element}.{connector}")
        transformation = connection.find(_q(SSC_NS, "LinearTransformation"))
        if transformation is None:
            transformation = connection.find(_q(SSD_NS, "LinearTransformation"))
        if transformation is not None and (
                _attribute_number(path, f"{where}: LinearTransformation", transformation, "factor", 1.0) != 1.0
                or _attribute_number(path, f"{where}: LinearTransformation", transformation, "offset", 0.0) != 0.0):
            raise InputError(f"{path}: {where}: {ends[0]} -> {ends[1]}: linear transformations are not supported")
        for other in ("BooleanMappingTransformation", "IntegerMappingTransformation",
                      "EnumerationMappingTransformation"):
            if connection.find(_q(SSC_NS, other)) is not None:
                raise InputError(f"{path}: {where}: {ends[0]} -> {ends[1]}: {other} is not supported")
        connections.append({"from": ends[0], "to": ends[1]})
        if ends[0] not in sources:
            sources.append(ends[0])

    default = root.find(_q(SSD_NS, "DefaultExperiment"))
    start, stop = 0.0, None
    if default is not None:
        try:
            start = float(default.get("startTime", "0"))
            stop = float(default.get("stopTime")) if default.get("stopTime") is not None else None
        except ValueError:
            raise InputError(f"{path}: {SSD_MEMBER}: DefaultExperiment: startTime/stopTime is not a number") from None
    ours = _our_annotation(path, root)
    experiment: dict[str, Any] = {"start": start, "stop": stop, "step": _step_from_ssd(root) or DEFAULT_STEP,
                                  "master": "gauss-seidel", "extrapolation": 0, "init_iterations": 100,
                                  "init_tolerance": 1e-10, "cross_check": False, "limits": {}}
    record: dict[str, Any] = {"signals": sources or ["*.*"], "decimation": 1}
    # a package made elsewhere says nothing of seat signals: no ISO 2631 metrics unless asked for
    data: dict[str, Any] = {"description": system.get("description", ""), "seed": None,
                            "metrics": {"enabled": False}}
    if ours is not None:
        data["metrics"] = ours.get("metrics", data["metrics"])
        unknown = set(ours.get("experiment", {})) - set(experiment)
        if unknown:
            raise InputError(f"{path}: annotation {ANNOTATION_TYPE}: unknown experiment key(s) {sorted(unknown)}")
        experiment.update(ours.get("experiment", {}))
        record.update(ours.get("record", {}))
        data["description"] = ours.get("description", data["description"])
        seed = ours.get("seed")
        data["seed"] = seed
        # parameters that only carried the run's seed go back to being given by `seed`, so that
        # `--set seed=N` works on the package as on the YAML file
        for name in ours.get("seeded_components", []):
            parameters = components.get(name, {}).get("parameters", {})
            if seed is not None and parameters.get("seed") == seed:
                del parameters["seed"]
    data.update({"components": components, "connections": connections, "experiment": experiment, "record": record})
    return data


def _origins(data: dict[str, Any], origin: str) -> dict[tuple[str, ...], str]:
    origins: dict[tuple[str, ...], str] = {}

    def walk(value: Any, key_path: tuple[str, ...]) -> None:
        origins[key_path] = origin
        if isinstance(value, dict):
            for key, child in value.items():
                walk(child, key_path + (str(key),))

    walk(data, ())
    return origins


def read_ssp(path: str | Path, overrides: list[str] | None = None) -> tuple[RunConfig, LoadedConfig]:
    """Read an SSP as a run configuration; `overrides` are `--set KEY=VALUE` as for a YAML file."""
    path = Path(path).resolve()
    if not path.is_file():
        raise InputError(f"{path}: SSP file not found")
    try:
        data = ssp_data(path)
    except (ValueError, TypeError, KeyError, AttributeError) as e:  # a structure no check above foresaw
        raise InputError(f"{path}: malformed System Structure Package ({type(e).__name__}: {e})") from None
    loaded = LoadedConfig(data, path, _origins(data, str(path)))
    for override in overrides or []:
        apply_override(loaded, override)
    if loaded.data["experiment"].get("stop") is None:
        raise InputError(f"{path}: {SSD_MEMBER}: DefaultExperiment has no stopTime; "
                         "give one with --set experiment.stop=T")
    return parse_run_config(loaded), loaded
