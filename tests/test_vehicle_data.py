"""configs/xt28.yaml: every number carries its source, and computed entries match what they are
computed from (so the one source of truth cannot drift)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.config.vehicle import load_vehicle


def leaves(node, path=()):
    if isinstance(node, dict) and "value" in node:
        yield path, node
    elif isinstance(node, dict):
        for key, child in node.items():
            yield from leaves(child, path + (key,))


def test_every_value_has_a_unit_and_a_source():
    data = load_vehicle()
    found = list(leaves({k: v for k, v in data.items() if k != "sprung_components"}))
    assert len(found) > 40
    for path, leaf in found:
        assert leaf.get("source"), ".".join(path)
        assert "unit" in leaf, ".".join(path)
    for component in data["sprung_components"]:
        assert component.get("source"), component["name"]


def test_chassis_mass_centre_and_inertia_match_the_component_build_up():
    data = load_vehicle()
    parts = data["sprung_components"]
    m = np.array([p["mass"] for p in parts])
    x = np.array([p["x"] for p in parts])
    z = np.array([p["z"] for p in parts])
    box = np.array([p["box"] for p in parts])
    total = m.sum()
    xc, zc = (m * x).sum() / total, (m * z).sum() / total
    dx, dz = x - xc, z - zc
    ixx = (m * ((box[:, 1] ** 2 + box[:, 2] ** 2) / 12 + dz**2)).sum()
    iyy = (m * ((box[:, 0] ** 2 + box[:, 2] ** 2) / 12 + dx**2 + dz**2)).sum()
    izz = (m * ((box[:, 0] ** 2 + box[:, 1] ** 2) / 12 + dx**2)).sum()
    ixz = -(m * dx * dz).sum()
    chassis = data["chassis"]
    assert chassis["mass"]["value"] == pytest.approx(total, rel=1e-6)
    assert chassis["cm_x"]["value"] == pytest.approx(xc, abs=1e-4)
    assert chassis["cm_z"]["value"] == pytest.approx(zc, abs=1e-4)
    for key, value in {"Ixx": ixx, "Iyy": iyy, "Izz": izz, "Ixz": ixz}.items():
        assert chassis[key]["value"] == pytest.approx(value, rel=1e-4), key


def test_machine_mass_is_the_thesis_total():
    """Thesis Appendix A: 16 802 kg with arms and rims, + 6 tires of 367.71 kg + 10 t of logs."""
    data = load_vehicle()
    unit = data["arm"]["mass"]["value"] + data["wheel"]["mass"]["value"]
    total = data["chassis"]["mass"]["value"] + 6 * unit
    assert total == pytest.approx(16802 + 6 * 367.71 + 10000, rel=1e-6)


def test_design_hub_height_and_clearance_are_consistent():
    data = load_vehicle()
    arm, tire = data["arm"], data["tire"]
    weight_per_wheel = (16802 + 6 * 367.71 + 10000) * 9.81 / 6
    deflection = weight_per_wheel / tire["stiffness"]["value"]
    assert tire["design_hub_height"]["value"] == pytest.approx(tire["unloaded_radius"]["value"] - deflection, abs=1e-3)
    clearance = (tire["design_hub_height"]["value"] - arm["length"]["value"] * math.sin(arm["mean_angle"]["value"])
                 - arm["underside_below_pivot"]["value"])
    assert clearance == pytest.approx(0.712, abs=1e-3)  # thesis Table 2


def test_controller_levers_are_the_unit_distances_from_the_centre_of_mass():
    data = load_vehicle()
    layout, cm_x = data["layout"], data["chassis"]["cm_x"]["value"]
    levers = data["controller_levers"]
    for axle in ("front", "middle", "rear"):
        assert levers[f"x_{axle}"]["value"] == pytest.approx(layout[f"axle_x_{axle}"]["value"] - cm_x, abs=1e-4)
    assert levers["y_left"]["value"] == pytest.approx(-layout["track"]["value"] / 2)
    assert levers["y_right"]["value"] == pytest.approx(layout["track"]["value"] / 2)


def test_quarter_vehicle_shares():
    data = load_vehicle()
    shares = data["quarter_vehicle"]
    assert shares["unsprung_mass"]["value"] == pytest.approx(data["arm"]["mass"]["value"] + data["wheel"]["mass"]["value"])
    assert shares["sprung_mass"]["value"] == pytest.approx(data["chassis"]["mass"]["value"] / 6, rel=1e-6)
