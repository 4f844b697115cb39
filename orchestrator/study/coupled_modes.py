"""The coupled machine's linear modes: the body's linear model closed through the other components.

Every other component connected to the body (the suspension, the tires, the road) enters by the
derivatives of its outputs with respect to its inputs (fmi2SetReal of an input, fmi2GetReal of the
outputs, no step) on its co-simulation instance at the initialized state. The body's inputs then
follow from its states: du = K dx, and the coupled machine is d(dx)/dt = (A + B K) dx. A component
with internal dynamics (a controller's lag or filter) is not a map from inputs to outputs; it is
refused (docs/linear-model.md says how this is found).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orchestrator.errors import InputError, SimulationError
from orchestrator.master.loaded import LoadedSystem
from orchestrator.study.linear_model import LinearModel

MEMORY_TOLERANCE = 0.01  # a step may move the perturbed outputs by this share of their feedthrough change
SHAPE_SHARE = 0.5  # a state takes part in a mode's name if its share is at least this of the largest


@dataclass
class Feedthrough:
    """One component's linearized outputs about the initialized state: d(outputs) = J d(inputs)."""

    component: int
    inputs: list[int]  # value references
    outputs: list[int]
    input_names: list[str]
    output_names: list[str]
    J: np.ndarray


def _real_links(loaded: LoadedSystem):  # noqa: ANN202
    return [link for link in loaded.system.links if link.kind == "Real"]


def feedthrough(loaded: LoadedSystem, k: int, relative: float, varying: set[str]) -> Feedthrough:
    """Central differences of component k's connected outputs with respect to those of its connected
    inputs whose source varies with the body's states (`varying`: 'component.variable' of sources);
    the columns of the others are 0 (a signal that stays constant, such as a static preload or a
    radius, is not perturbed: an FMU may refuse a value that contradicts its parameters)."""
    links = _real_links(loaded)
    inputs = list(dict.fromkeys((l.target_vr, l.target_name) for l in links if l.target == k))
    outputs = list(dict.fromkeys((l.source_vr, l.source_name) for l in links if l.source == k))
    fed_by = {l.target_name: l.source_name for l in links if l.target == k}
    slave, component = loaded.slaves[k], loaded.system.components[k]
    in_vrs, out_vrs = [vr for vr, _ in inputs], [vr for vr, _ in outputs]
    J = np.zeros((len(outputs), len(inputs)))
    if inputs and outputs:
        u0 = np.array(slave.getReal(in_vrs))
        for j, (vr, name) in enumerate(inputs):
            if fed_by[name] not in varying:
                continue
            h = relative * max(abs(u0[j]), 1.0)
            try:
                slave.setReal([vr], [u0[j] + h])
                plus = np.array(slave.getReal(out_vrs))
                slave.setReal([vr], [u0[j] - h])
                minus = np.array(slave.getReal(out_vrs))
                slave.setReal([vr], [u0[j]])
            except Exception:
                raise SimulationError(f"{component.name} ({component.fmu.path.name}): its outputs could not be "
                                      f"evaluated with {name} perturbed by {h:.3g}: "
                                      f"{loaded.logs[k].last_error()}") from None
            J[:, j] = (plus - minus) / (2.0 * h)
    return Feedthrough(k, in_vrs, out_vrs, [n for _, n in inputs], [n for _, n in outputs], J)


def feedthroughs(loaded: LoadedSystem, model: LinearModel, body: int, components: list[int],
                 relative: float) -> dict[int, Feedthrough]:
    """Every component's feedthrough, perturbing only inputs whose source moves with the body's
    states: the body's outputs with a non-zero row of C or D, then, until nothing changes, the
    outputs with a non-zero derivative with respect to such an input."""
    body_name = loaded.system.components[body].name
    varying = {f"{body_name}.{name}" for name, c, d in zip(model.outputs, model.C, model.D)
               if np.any(c) or np.any(d)}
    while True:
        found = {k: feedthrough(loaded, k, relative, varying) for k in components}
        moved = {name for f in found.values() for name, row in zip(f.output_names, f.J) if np.any(row)}
        if moved <= varying:
            return found
        varying |= moved


def internal_dynamics(loaded: LoadedSystem, through: Feedthrough, relative: float, body: int) -> str | None:
    """A note if component `through.component` has internal dynamics its feedthrough misses: after a
    perturbation of the inputs it responds to, one communication step with the inputs held moves its
    outputs to the body by more than MEMORY_TOLERANCE of the largest feedthrough change. None if not.
    Leaves the component stepped (call it last)."""
    k = through.component
    slave, component = loaded.slaves[k], loaded.system.components[k]
    to_body = [i for i, name in enumerate(through.output_names)
               if any(l.source == k and l.target == body and l.source_name == name for l in _real_links(loaded))]
    responsive = [j for j in range(len(through.inputs)) if np.any(through.J[:, j])]
    if not responsive or not to_body:
        return None
    vrs = [through.inputs[j] for j in responsive]
    u0 = np.array(slave.getReal(vrs))
    y0 = np.array(slave.getReal(through.outputs))
    du = relative * np.maximum(np.abs(u0), 1.0)
    predicted = y0 + through.J[:, responsive] @ du
    experiment = loaded.system.config.experiment
    try:
        slave.setReal(vrs, list(u0 + du))
        slave.doStep(experiment.start, experiment.step)
        stepped = np.array(slave.getReal(through.outputs))
    except Exception:
        raise SimulationError(f"{component.name} ({component.fmu.path.name}): a step with perturbed inputs failed: "
                              f"{loaded.logs[k].last_error()}") from None
    moved = float(np.max(np.abs(predicted - y0)[to_body]))
    drift = np.abs(stepped - predicted)[to_body]
    worst = int(np.argmax(drift))
    share = drift[worst] / max(moved, 1e-300)
    if share <= MEMORY_TOLERANCE:
        return None
    return (f"{component.name} ({component.fmu.path.name}) has internal dynamics the feedthrough misses: one step "
            f"of {experiment.step:g} s with its perturbed inputs held moved {through.output_names[to_body[worst]]} "
            f"by {100 * share:.3g} % of the largest feedthrough change")


def closed_loop(model: LinearModel, loaded: LoadedSystem, body: int, relative: float) -> tuple[np.ndarray, list[str]]:
    """A + B K: the body's states with every other connected component closed around it; and a note
    for each component with internal dynamics the closure leaves out. Steps the other components
    once (to find those dynamics): initialize `loaded` again before running it."""
    links = _real_links(loaded)
    components = sorted(({l.source for l in links} | {l.target for l in links}) - {body})
    throughs = feedthroughs(loaded, model, body, components, relative)
    # the exchanged signals: the body's outputs (y), then each other component's connected outputs (z)
    body_name = loaded.system.components[body].name
    slot: dict[tuple[int, str], int] = {(body, f"{body_name}.{name}"): i for i, name in enumerate(model.outputs)}
    for k in components:
        for name in throughs[k].output_names:
            slot[(k, name)] = len(slot)
    ny, n = len(model.outputs), len(slot)
    nu = len(model.inputs)
    # incidence: the input of (component, input name) <- factor x signal slot
    incidence: dict[tuple[int, str], tuple[int, float]] = {}
    for link in _real_links(loaded):
        incidence[(link.target, link.target_name)] = (slot[(link.source, link.source_name)], link.factor)
    # unknowns w = [signals (n), body inputs (nu)]:  signals = [C dx + D du ; J (P signals)],  du = P_u signals
    M = np.eye(n + nu)
    rhs = np.zeros((n + nu, len(model.states)))
    M[:ny, n:] = -model.D
    rhs[:ny] = model.C
    for k in components:
        through = throughs[k]
        rows = [slot[(k, name)] for name in through.output_names]
        for j, name in enumerate(through.input_names):
            source, factor = incidence[(k, name)]
            M[rows, source] -= factor * through.J[:, j]
    for i, name in enumerate(model.inputs):
        key = (body, f"{body_name}.{name}")
        if key in incidence:
            source, factor = incidence[key]
            M[n + i, source] -= factor
    try:
        K = np.linalg.solve(M, rhs)[n:]
    except np.linalg.LinAlgError:
        raise InputError("the coupled machine's algebraic loop (the body's inputs from its states through the "
                         "other components) is singular at the operating point") from None
    notes = [note for note in (internal_dynamics(loaded, throughs[k], relative, body) for k in components) if note]
    return model.A + model.B @ K, notes


@dataclass
class Mode:
    """One eigenvalue of the coupled machine (a complex pair once, by its upper half)."""

    eigenvalue: complex  # 1/s
    natural_frequency: float  # |lambda| / 2 pi, Hz
    damped_frequency: float  # Im(lambda) / 2 pi, Hz (0 for a real eigenvalue)
    damping_ratio: float  # -Re(lambda) / |lambda|
    states: list[str]  # the position states that carry it, the largest first
    shares: list[float]  # their displacement shares, relative to the largest

    @property
    def name(self) -> str:
        return mode_name(self.states)


# What a mode is called after the state that carries most of its displacement (the body's ME states).
MODE_NAMES = {"q_z": "heave", "q_pitch": "pitch", "q_roll": "roll", "q_x": "longitudinal", "q_y": "lateral",
              "q_yaw": "yaw", "q_drive": "drive servo"}
WHEEL_STATE_PREFIX = "q_arm_"  # a per-wheel arm angle: wheel hop


def mode_name(states: list[str]) -> str:
    first = states[0]
    if first.startswith(WHEEL_STATE_PREFIX):
        wheels = [s[len(WHEEL_STATE_PREFIX):] for s in states if s.startswith(WHEEL_STATE_PREFIX)]
        return "wheel hop " + "+".join(wheels)
    return MODE_NAMES.get(first, first)


def displacement_levers(model: LinearModel, units: dict[str, str]) -> np.ndarray:
    """For each state, the metres of displacement one unit of it gives at the body's outputs in metres
    (RMS over those outputs; a state in metres that moves none of them: 1; a rate: 0), so that
    angles and lengths compare in a mode shape."""
    metres = [i for i, name in enumerate(model.outputs) if units.get(name) == "m"]
    levers = np.zeros(len(model.states))
    for j, name in enumerate(model.states):
        if units.get(name) not in ("m", "rad"):
            continue
        lever = float(np.sqrt(np.mean(model.C[metres, j] ** 2))) if metres else 0.0
        levers[j] = lever if lever > 0.0 else (1.0 if units.get(name) == "m" else 0.0)
    return levers


def modes(A: np.ndarray, model: LinearModel, units: dict[str, str]) -> list[Mode]:
    """The eigenvalues of A, each complex pair once, in order of natural frequency, each named by
    the position states that carry its displacement."""
    eigenvalues, vectors = np.linalg.eig(A)
    levers = displacement_levers(model, units)
    out = []
    for i in np.argsort(np.abs(eigenvalues), kind="stable"):
        value = complex(eigenvalues[i])
        if value.imag < 0.0:
            continue
        size = abs(value)
        displacement = np.abs(vectors[:, i]) * levers
        order = [j for j in np.argsort(-displacement, kind="stable")
                 if displacement[j] >= SHAPE_SHARE * displacement.max() > 0.0]
        out.append(Mode(value, size / (2 * np.pi), value.imag / (2 * np.pi), -value.real / size if size else 0.0,
                        [model.states[j] for j in order],
                        [float(displacement[j] / displacement.max()) for j in order]))
    return out


def mode_lines(found: list[Mode]) -> list[str]:
    """The eigen table, one mode a line."""
    lines = [f"{'mode':28s} {'f_n (Hz)':>9s} {'f_d (Hz)':>9s} {'zeta':>7s}  eigenvalue (1/s)   carried by"]
    for mode in found:
        carried = ", ".join(f"{s} {share:.2f}" for s, share in zip(mode.states[:4], mode.shares[:4]))
        lines.append(f"{mode.name:28s} {mode.natural_frequency:9.4f} {mode.damped_frequency:9.4f} "
                     f"{mode.damping_ratio:7.3f}  {mode.eigenvalue.real:9.4g}{mode.eigenvalue.imag:+9.4g}j  {carried}")
    return lines
