"""Bindings: a parameter given once and set in every FMU that needs it.

    bindings:                         # target component: {target parameter: source component.parameter}
      body: {tire_k_static: tire.stiffness, tire_r0: tire.unloaded_radius}
      susp: {tire_stiffness: tire.stiffness}

When the system is built, each target parameter takes the value of its source: the value the config
(or `--set`) gives the source, else the source FMU's own start value. So swapping the tire FMU, or
setting its stiffness once, reaches the body's equilibrium and the controllers' estimators. A target
may not also be set directly, and an optimizer may not drive a target (it drives the source, and the
targets follow). Sources may themselves be targets (chains); a cycle is an error. A target bound to
null is unbound (`--set bindings.susp.tire_damping=null`: a controller that assumes another tire).
"""

from __future__ import annotations

from typing import Any, Callable

from orchestrator.errors import InputError, did_you_mean

Key = tuple[str, str]  # (component, parameter)


def _parameter_names(component: Any) -> list[str]:
    return [v.name for v in component.fmu.variables.values() if v.causality == "parameter"]


def _start_value(component: Any, name: str) -> Any:
    variable = component.fmu.variables[name]
    text = variable.start
    if variable.type == "Real":
        return float(text)
    if variable.type in ("Integer", "Enumeration"):
        return int(text)
    if variable.type == "Boolean":
        return text in (True, "true", "1", 1)
    return "" if text is None else str(text)


def _parse_source(text: str, where: str) -> Key:
    component, dot, parameter = text.partition(".")
    if not dot or not component or not parameter or "." in parameter:
        raise InputError(f"{where}: '{text}' is not COMPONENT.PARAMETER (e.g. tire.stiffness)")
    return component, parameter


def read_bindings(bindings: dict[str, dict[str, str | None]], components: dict[str, Any],
                  where: Callable[[str, str], str]) -> dict[Key, Key]:
    """target -> source for every binding, each end checked against the FMUs' parameters;
    `where(component, parameter)` names the config file and key of a binding (for messages)."""
    result: dict[Key, Key] = {}
    for target_component, targets in bindings.items():
        for target_parameter, source_text in targets.items():
            if source_text is None:
                continue
            here = where(target_component, target_parameter)
            if target_component not in components:
                raise InputError(f"{here}: unknown component '{target_component}'"
                                 f"{did_you_mean(target_component, components)}; components: {', '.join(components)}")
            names = _parameter_names(components[target_component])
            if target_parameter not in names:
                raise InputError(f"{here}: {components[target_component].fmu.path.name} has no parameter "
                                 f"'{target_parameter}'{did_you_mean(target_parameter, names)}")
            if not isinstance(source_text, str):
                raise InputError(f"{here}: expected the source as COMPONENT.PARAMETER, found {source_text!r}")
            source = _parse_source(source_text, here)
            if source[0] not in components:
                raise InputError(f"{here}: '{source_text}' names an unknown component '{source[0]}'"
                                 f"{did_you_mean(source[0], components)}; components: {', '.join(components)}")
            source_names = _parameter_names(components[source[0]])
            if source[1] not in source_names:
                raise InputError(f"{here}: '{source_text}': {components[source[0]].fmu.path.name} has no "
                                 f"parameter '{source[1]}'{did_you_mean(source[1], source_names)}")
            if source == (target_component, target_parameter):
                raise InputError(f"{here}: binds {source_text} to itself")
            result[(target_component, target_parameter)] = source
    for target in result:
        _refuse_cycle(result, target, where)
    return result


def _refuse_cycle(bindings: dict[Key, Key], target: Key, where: Callable[[str, str], str]) -> None:
    """InputError naming the file and key of every binding in a cycle through `target`."""
    seen = [target]
    key = target
    while key in bindings:
        key = bindings[key]
        if key in seen:
            cycle = seen[seen.index(key):] + [key]
            chain = " -> ".join(f"{c}.{p}" for c, p in cycle)
            links = "; ".join(dict.fromkeys(where(*link) for link in cycle[:-1]))
            raise InputError(f"{where(*cycle[0])}: bindings: cycle {chain} (written at {links})")
        seen.append(key)


def root_source(bindings: dict[Key, Key], target: Key) -> Key:
    """The parameter a target finally takes its value from (through chains); a cycle is an error."""
    seen = [target]
    key = target
    while key in bindings:
        key = bindings[key]
        if key in seen:
            chain = " -> ".join(f"{c}.{p}" for c, p in seen + [key])
            raise InputError(f"bindings: cycle {chain}")
        seen.append(key)
    return key


def bound_values(bindings: dict[Key, Key], components: dict[str, Any]) -> dict[Key, Any]:
    """The value of every target: its root source's configured value or FMU start value."""
    values = {}
    for target in bindings:
        component, parameter = root_source(bindings, target)
        source = components[component]
        values[target] = (source.parameters[parameter] if parameter in source.parameters
                          else _start_value(source, parameter))
    return values


def bound_source(bindings: dict[Key, Key], key: Key) -> Key | None:
    """The parameter `key` finally takes its value from, or None if it is not bound."""
    return root_source(bindings, key) if key in bindings else None


def expand_overrides(bindings: dict[Key, Key], overrides: dict[Key, Any]) -> dict[Key, Any]:
    """`overrides` plus the bound targets of every overridden source (an optimizer's design); an
    override of a target itself is refused."""
    for key in overrides:
        source = bound_source(bindings, key)
        if source:
            raise InputError(f"{key[0]}.{key[1]} is bound to {source[0]}.{source[1]} (bindings:); "
                             f"set {source[0]}.{source[1]} instead, and {key[0]}.{key[1]} follows "
                             f"(or unbind it: bindings.{key[0]}.{key[1]}=null)")
    expanded = dict(overrides)
    for target in bindings:
        source = root_source(bindings, target)
        if source in overrides:
            expanded[target] = overrides[source]
    return expanded
