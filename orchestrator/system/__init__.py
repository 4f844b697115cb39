"""Layer 3: a system of FMU components, their parameters and connections, built from a run config.

Everything here is checked before an FMU is instantiated: every connection exists, runs from an
output to an input, joins types FMI can pass (the same type, or an Integer and an Enumeration) and
equal units, and no input is fed twice; every parameter exists and
lies in its declared range; the Gauss–Seidel order follows from the direct-feedthrough graph.
"""

from orchestrator.system.assembly import Component, Link, RecordedSignal, System, build_system, check_parameter_value

__all__ = ["Component", "Link", "RecordedSignal", "System", "build_system", "check_parameter_value"]
