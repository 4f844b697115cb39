"""The System Structure Description as objects: the part of SSP 1.0 that cosim reads and writes.

One system of FMU components, their connectors, the connections between them, parameter bindings
with their values, units, a default experiment and annotations. What the model has no class for
(nested systems, signal dictionaries, parameter mappings, transformations other than the
identity, Enumeration and Binary values) the reader refuses. Plain data: no XML, no files, no
knowledge of run configurations.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Literal
from xml.etree import ElementTree as ET

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
FMU_TYPE = "application/x-fmu-sharedlibrary"  # the one component type cosim runs
SSV_TYPE = "application/x-ssp-parameter-set"  # the one parameter binding type cosim reads
SSD_MEMBER = "SystemStructure.ssd"  # the package member holding the SSD
COSIM_NS = "https://github.com/forestry-cosim/ssp-annotation/1"
COSIM_ANNOTATION_TYPE = "org.forestry-cosim.experiment"  # cosim's own: what SSP 1.0 has no place for
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OSP_ANNOTATION_TYPE = "com.opensimulationplatform"  # the Open Simulation Platform's (libcosim's)

ValueType = Literal["Real", "Integer", "Boolean", "String"]


@dataclass
class Annotation:
    """Tool-specific data: a type name and at most one XML element of that tool's making."""

    type: str
    content: ET.Element | None = None


@dataclass
class Connector:
    """One variable a component shows to the system. `type` None: the FMU's own type applies;
    `unit` is a name defined in the SSD's units (Real only); `line`: where the SSD declares it, if
    read from one."""

    name: str
    kind: str  # input, output, parameter, calculatedParameter or inout
    type: str | None = None  # Real, Integer, Boolean, String, Enumeration or Binary
    unit: str | None = None
    line: int | None = None
    enumeration: str | None = None  # for an Enumeration: the name of its ssc:Enumeration in the SSD


@dataclass
class Enumeration:
    """A named set of items (name, value), which Enumeration connectors refer to."""

    name: str
    items: list[tuple[str, int]]


@dataclass
class Parameter:
    """One value of a parameter set; `name` is relative to its binding's prefix. `unit`: the unit the
    value is given in, if it says (cosim converts none); `line`: where its file gives it, if read."""

    name: str
    type: ValueType
    value: float | int | bool | str
    unit: str | None = None
    line: int | None = None


@dataclass
class ParameterSet:
    """An ssv:ParameterSet, inline in the SSD or a file of the package."""

    name: str
    parameters: list[Parameter] = field(default_factory=list)
    version: str = "1.0"


@dataclass
class ParameterBinding:
    """Values for the parameters of a component or, named COMPONENT.VARIABLE, of the system's
    components. `source`: the package member holding the set, None when it is inline."""

    parameter_set: ParameterSet
    source: str | None = None
    prefix: str = ""


@dataclass
class Component:
    """An FMU of the system; `source` is the FMU's URI relative to the package root."""

    name: str
    source: str
    connectors: list[Connector] = field(default_factory=list)
    parameter_bindings: list[ParameterBinding] = field(default_factory=list)
    annotations: list[Annotation] = field(default_factory=list)


@dataclass
class Connection:
    """An output of one component wired to an input of another; a Real one may carry a linear
    transformation (the input receives factor * output + offset)."""

    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    factor: float = 1.0
    offset: float = 0.0


@dataclass
class System:
    """The one system: its components, connections and system-level parameter bindings (which take
    precedence over the components' own)."""

    name: str
    description: str = ""
    elements: list[Component] = field(default_factory=list)
    connections: list[Connection] = field(default_factory=list)
    parameter_bindings: list[ParameterBinding] = field(default_factory=list)
    annotations: list[Annotation] = field(default_factory=list)


@dataclass
class Unit:
    """A unit by name: the exponents of the SI base units (kg, m, s, A, K, mol, cd, rad) it is made
    of, in order, and the factor and offset to them (1 g = 1e-3 kg)."""

    name: str
    exponents: dict[str, int]
    factor: float = 1.0
    offset: float = 0.0


@dataclass
class DefaultExperiment:
    """Start and stop time, s; stop None: the SSD does not say."""

    start: float = 0.0
    stop: float | None = None
    annotations: list[Annotation] = field(default_factory=list)


@dataclass
class SystemStructureDescription:
    """An SSD. `master_step_size` (s) is read only: the step of the fixed-step master its annotations
    describe (the Open Simulation Platform's FixedStepAlgorithm, an SSP 1.1 SimulationInformation or
    another tool's FixedStepMaster); SSP 1.0 has no element for it."""

    name: str
    system: System
    version: str = "1.0"
    generation_tool: str | None = None
    units: list[Unit] = field(default_factory=list)
    default_experiment: DefaultExperiment | None = None
    enumerations: list[Enumeration] = field(default_factory=list)
    annotations: list[Annotation] = field(default_factory=list)
    master_step_size: float | None = None

    def all_annotations(self) -> Iterator[Annotation]:
        """Every annotation, in the order of the SSD file."""
        for component in self.system.elements:
            yield from component.annotations
        yield from self.system.annotations
        if self.default_experiment is not None:
            yield from self.default_experiment.annotations
        yield from self.annotations
