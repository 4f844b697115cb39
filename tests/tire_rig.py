"""A quasi-static tire test rig: the road FMU and one tire FMU, driven through fmpy (an importer this
project did not write), one wheel (fl) pressed onto the road with a constant load.

At each hub position x the rig finds the hub height at which the tire carries `load` (secant steps
on the tire's own force output, inputs at rest), as a flat-plank or cleat test rig does at constant
load. With a very stiff tire this is the path of a rigid wheel; the tire's effective height is what
an enveloping tire makes of the road there.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

R0 = 0.72486  # m, thesis Appendix B
CAMS = 5      # the enveloping tire's row of cams


class _Slave:
    def __init__(self, fmu: Path, parameters: dict) -> None:
        self.description = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.slave = FMU2Slave(guid=self.description.guid, unzipDirectory=extract(str(fmu)),
                               modelIdentifier=self.description.coSimulation.modelIdentifier,
                               instanceName=fmu.stem)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        for name, value in parameters.items():
            if isinstance(value, str):
                self.slave.setString([self.vr[name]], [value])
            else:
                self.slave.setReal([self.vr[name]], [float(value)])
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def set(self, **values: float) -> None:
        self.slave.setReal([self.vr[n] for n in values], [float(v) for v in values.values()])

    def get(self, *names: str) -> list[float]:
        return self.slave.getReal([self.vr[n] for n in names])

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()


@dataclass
class RigResult:
    x: np.ndarray               # hub positions, m
    hub_z: np.ndarray           # hub height carrying the load, m
    effective_height: np.ndarray  # m (the road under the hub for a point tire)
    normal_force: np.ndarray    # N (the load, to the solver's tolerance)


def profile_csv(folder: Path, x: np.ndarray, z: np.ndarray) -> Path:
    """A road profile file (both tracks alike) for the road FMU's mode csv."""
    path = Path(folder) / "profile.csv"
    np.savetxt(path, np.column_stack([x, z]), delimiter=",", header="x,z", comments="", fmt="%.9g")
    return path


def press(fmus: dict[str, Path], tire: str, profile: Path, xs: np.ndarray, load: float,
          tire_parameters: dict | None = None, dx: float = 0.0025) -> RigResult:
    """The hub height carrying `load` at every x of `xs` (m), for tire `tire_point` or `tire_envelope`
    on the profile, the road gridded at `dx`."""
    tire_parameters = dict(tire_parameters or {})
    radius = tire_parameters.get("unloaded_radius", R0)
    envelope = tire == "tire_envelope"
    first = float(np.loadtxt(profile, delimiter=",", skiprows=1)[0, 0])
    last = float(np.loadtxt(profile, delimiter=",", skiprows=1)[-1, 0])
    road = _Slave(fmus["road"], {"mode": "csv", "profile_file": str(profile), "x_start": first,
                                 "length": last - first, "dx": dx,
                                 "envelope_radius": radius if envelope else 0.0})
    wheel = _Slave(fmus[tire], tire_parameters)
    try:
        half_base = wheel.get("cam_half_base_fl")[0] if envelope else 0.0
        stiffness = wheel.get("stiffness")[0] if "stiffness" in wheel.vr else None
        hub, height, force = [], [], []
        z = radius - load / stiffness
        for x in xs:
            road.set(hub_x_fl=x, cam_half_base_fl=half_base)
            if envelope:
                names = [f"cam_{what}_{k}_fl" for k in range(CAMS) for what in ("z", "dzdx")] + ["cam_base_fl"]
                wheel.set(**dict(zip(names, road.get(*names))), road_cam_radius=road.get("cam_radius")[0])
            else:
                road_z, slope = road.get("road_z_fl", "road_dzdx_fl")
                wheel.set(road_z_fl=road_z, road_dzdx_fl=slope)
            z = _carrying(wheel, load, z, stiffness)
            hub.append(z)
            force.append(wheel.get("normal_force_fl")[0])
            height.append(wheel.get("effective_height_fl")[0] if envelope else road.get("road_z_fl")[0])
        return RigResult(np.asarray(xs, float), np.array(hub), np.array(height), np.array(force))
    finally:
        road.close()
        wheel.close()


def _carrying(wheel: _Slave, load: float, z: float, stiffness: float) -> float:
    """Secant steps on the hub height until the tire's force is the load (the force is linear in the
    height while the tire is in contact, so two or three steps end it)."""
    def force(height: float) -> float:
        wheel.set(hub_z_fl=height)
        return wheel.get("normal_force_fl")[0]

    f = force(z)
    if f <= 0.0:  # airborne at the guess: come down until the tire touches
        while f <= 0.0:
            z -= 0.01
            f = force(z)
    for _ in range(50):
        step = (f - load) / stiffness
        z += step
        f = force(z)
        if abs(f - load) <= 1e-9 * load:
            break
    return z


def rig_folder() -> Path:
    return Path(tempfile.mkdtemp(prefix="tire_rig_"))
