"""XT28 vehicle body (fmu_src/xt28_body): the mechanics of body.c through ctypes, and the FMU.

body.c is compiled on its own (no FMI), with the fixture tests/fixtures/body_benchmark.c, into the
test's tmp directory.  References: thesis Table 2
and the XT28 ECU source (geometry, docs/data-sources.md), conservation laws (free flight), static equilibrium.
"""

from __future__ import annotations

import ctypes
import math
import pathlib
import subprocess

import numpy as np
import pytest
import yaml

from tests.fixture_paths import FIXTURES

ROOT = pathlib.Path(__file__).resolve().parents[1]
SRC = ROOT / "fmu_src" / "xt28_body" / "body.c"
COMMON = ROOT / "fmu_src" / "common"  # fixed_step.h
BENCHMARK = FIXTURES / "body_benchmark.c"

# Parameter order of enum BodyParam (body.h); defaults are the start values of model.yaml.
NAMES = [
    "chassis_mass", "chassis_cm_x", "chassis_cm_z", "chassis_Ixx", "chassis_Iyy", "chassis_Izz",
    "chassis_Ixz", "axle_x_front", "axle_x_middle", "axle_x_rear", "track", "arm_length",
    "arm_eye_distance", "arm_mount_distance", "arm_mount_angle", "arm_mean_angle",
    "arm_direction_front", "arm_direction_middle", "arm_direction_rear", "arm_mass",
    "arm_cm_distance", "arm_inertia_along", "arm_inertia_lateral", "arm_inertia_normal",
    "wheel_mass", "wheel_inertia_diameter", "underside_below_pivot", "design_hub_height",
    "tire_k_static", "tire_r0", "seat_x", "seat_y", "seat_z", "speed", "drive_damping",
    "drive_integral_gain", "gravity",
    "arm_angle_init", "init_roll_rate", "init_pitch_rate", "init_yaw_rate", "init_vz",
    "init_arm_rate", "relaxation_rate", "rolling_resistance", "rolling_speed", "arms_locked",
]
MODEL_YAML = ROOT / "fmu_src" / "xt28_body" / "model.yaml"
NW, NSTATE, NINPUT, NACCEL = 6, 25, 42, 9

# enum BodyOutput offsets
_scalar = ["seat_ax", "seat_ay", "seat_az", "x_cm", "y_cm", "z_cm", "z_cm_rate", "roll", "pitch",
           "yaw", "roll_rate", "pitch_rate", "yaw_rate", "energy", "angmom_x", "angmom_y", "angmom_z"]
_wheel = ["hub_x", "hub_y", "hub_z", "hub_vx", "hub_vy", "hub_vz", "hub_az", "wheel_heading",
          "wheel_roll_rate", "arm_angle", "arm_rate",
          "act_length", "act_rate", "chassis_vz", "clearance", "tire_fz_static", "act_force_static"]
OUT = {n: i for i, n in enumerate(_scalar)}
for j, n in enumerate(_wheel):
    OUT[n] = slice(len(_scalar) + 6 * j, len(_scalar) + 6 * j + 6)
NOUT = len(_scalar) + 6 * len(_wheel)


def model_yaml_parameters():
    """name -> start value of every parameter row of model.yaml ("vehicle:" references resolved)."""
    from orchestrator.config.vehicle import is_reference, resolve_reference
    rows = yaml.safe_load(MODEL_YAML.read_text())["variables"]
    values = {}
    for row in rows:
        if row["causality"] != "parameter":
            continue
        start = row["start"]
        values[row["name"]] = (resolve_reference(start, row["name"]) if is_reference(start)
                               else float(start))
    return values


def default_params(**override):
    """The model.yaml start values, without rolling resistance (these tests feed the body the tire
    loads alone, not the tires' longitudinal forces)."""
    table = model_yaml_parameters()
    values = {n: table[n] for n in NAMES}
    values["rolling_resistance"] = 0.0
    for k, v in override.items():
        assert k in values, k
        values[k] = float(v)
    return values


def compile_lib(outdir):
    so = pathlib.Path(outdir) / "libbody.so"
    subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC",
                    f"-I{COMMON}", f"-I{SRC.parent}", str(SRC), str(BENCHMARK), "-o", str(so), "-lm"],
                   check=True)
    lib = ctypes.CDLL(str(so))
    P = ctypes.POINTER(ctypes.c_double)
    lib.body_create.restype = ctypes.c_void_p
    lib.body_create.argtypes = [P, ctypes.c_int, ctypes.c_char_p, ctypes.c_size_t]
    lib.body_destroy.argtypes = [ctypes.c_void_p]
    lib.body_initial_state.argtypes = [ctypes.c_void_p, P]
    lib.body_static_inputs.argtypes = [ctypes.c_void_p, P]
    lib.body_derivatives.argtypes = [ctypes.c_void_p, P, P, P, P]
    lib.body_rk4_step.argtypes = [ctypes.c_void_p, P, P, ctypes.c_double, ctypes.c_int, P]
    lib.body_outputs.argtypes = [ctypes.c_void_p, P, P, P]
    lib.body_mass_matrix.argtypes = [ctypes.c_void_p, P, P]
    lib.body_actuator_length.argtypes = [ctypes.c_void_p, ctypes.c_double, P, P]
    lib.body_benchmark_derivatives.argtypes = [ctypes.c_void_p, ctypes.c_int]
    lib.body_benchmark_derivatives.restype = ctypes.c_double
    return lib


def _p(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


class Body:
    """One BodyModel instance."""

    def __init__(self, lib, **override):
        self.lib = lib
        self.params = default_params(**override)
        vals = np.array([self.params[n] for n in NAMES], dtype=float)
        err = ctypes.create_string_buffer(256)
        self.h = lib.body_create(_p(vals), len(vals), err, 256)
        self.error = err.value.decode()
        if not self.h:
            raise ValueError(self.error)

    def __del__(self):
        if getattr(self, "h", None):
            self.lib.body_destroy(self.h)

    def initial_state(self):
        x = np.zeros(NSTATE)
        self.lib.body_initial_state(self.h, _p(x))
        return x

    def static_forces(self):
        """The static tire loads and actuator forces (N)."""
        u = self.static_inputs()
        return u[18:24].copy(), u[0:6].copy()

    def static_inputs(self):
        """The inputs of the static equilibrium: actuator forces, tire loads, rolling resistance."""
        u = np.zeros(NINPUT)
        self.lib.body_static_inputs(self.h, _p(u))
        return u

    def derivatives(self, x, u):
        dx, acc = np.zeros(NSTATE), np.zeros(NACCEL)
        rc = self.lib.body_derivatives(self.h, _p(np.ascontiguousarray(x, float)),
                                       _p(np.ascontiguousarray(u, float)), _p(dx), _p(acc))
        assert rc == 0
        return dx, acc

    def step(self, x, u, h, nsub=1):
        acc = np.zeros(NACCEL)
        rc = self.lib.body_rk4_step(self.h, _p(x), _p(np.ascontiguousarray(u, float)), h, nsub, _p(acc))
        assert rc == 0
        return acc

    def outputs(self, x, acc=None):
        out = np.zeros(NOUT)
        self.lib.body_outputs(self.h, _p(np.ascontiguousarray(x, float)),
                              _p(acc) if acc is not None else None, _p(out))
        return out

    def mass_matrix(self, x):
        M = np.zeros(144)
        self.lib.body_mass_matrix(self.h, _p(np.ascontiguousarray(x, float)), _p(M))
        return M.reshape(12, 12)

    def actuator(self, alpha):
        l, dl = ctypes.c_double(), ctypes.c_double()
        self.lib.body_actuator_length(self.h, alpha, ctypes.byref(l), ctypes.byref(dl))
        return l.value, dl.value

    def simulate(self, u, t_end, h, nsub=1, record=("energy",)):
        x = self.initial_state()
        n = int(round(t_end / h))
        rec = {k: [] for k in record}
        acc = None
        for i in range(n + 1):
            out = self.outputs(x, acc)
            for k in record:
                rec[k].append(np.array(out[OUT[k]]))
            if i < n:
                acc = self.step(x, u, h, nsub)
        return x, {k: np.array(v) for k, v in rec.items()}


# ============================================================================ fixtures and helpers

@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    """body.c compiled on its own (no FMI) with the project's warning flags."""
    return compile_lib(tmp_path_factory.mktemp("body"))


@pytest.fixture(scope="module")
def body(lib):
    """The XT28 with configs/xt28.yaml data, arms at the mean angle."""
    return Body(lib)


def total_weight(b):
    p = b.params
    return (p["chassis_mass"] + NW * (p["arm_mass"] + p["wheel_mass"])) * p["gravity"]


def hold_on_springs(b, t_end, h, act_force=None, tire_damping_ratio=0.1, record=()):
    """Co-simulation of the body on linear point tires (k = tire_k_static, c = 0.1 k as the tire
    FMU) under zero-order hold, with constant actuator forces."""
    x = b.initial_state()
    w, f = b.static_forces()
    u = np.zeros(NINPUT)
    u[0:6] = f if act_force is None else act_force
    k, r0 = b.params["tire_k_static"], b.params["tire_r0"]
    rec = {n: [] for n in record}
    acc = None
    for i in range(int(round(t_end / h))):
        out = b.outputs(x, acc)
        for n in record:
            rec[n].append(np.array(out[OUT[n]]))
        u[18:24] = k * (r0 - out[OUT["hub_z"]]) - tire_damping_ratio * k * out[OUT["hub_vz"]]
        acc = b.step(x, u, h)
    return x, {n: np.array(v) for n, v in rec.items()}


# ============================================================================ 1. geometry (thesis Table 2)

def test_parameter_order_matches_model_yaml():
    """enum BodyParam order = the parameter rows of model.yaml (integrator_order and substeps are
    model.c's only)."""
    names = [n for n in model_yaml_parameters() if n not in ("substeps", "integrator_order")]
    assert names == NAMES


@pytest.mark.parametrize("alpha_deg, length, clearance", [
    (24.8, 0.820, 0.184), (-6.13, 1.049, 0.712), (-39.3, 1.320, 1.240)])
def test_table2_actuator_length_and_clearance(lib, alpha_deg, length, clearance):
    """Thesis Table 2: actuator length within 5 mm (about 0.5 deg of arm), clearance at the
    static-equilibrium placement within 10 mm, every wheel."""
    b = Body(lib, arm_angle_init=math.radians(alpha_deg))
    l, _ = b.actuator(math.radians(alpha_deg))
    assert abs(l - length) <= 0.005
    out = b.outputs(b.initial_state())
    assert np.all(np.abs(out[OUT["clearance"]] - clearance) <= 0.010), out[OUT["clearance"]]
    assert np.allclose(out[OUT["act_length"]], l, rtol=0, atol=1e-12)


def test_motion_ratio_at_mean_angle(body):
    """Thesis Table 2 and the actuator fit (docs/data-sources.md): l = 1.049 m, dl/dalpha = -0.475 m/rad,
    dz_hub/dalpha = 1.002 m/rad at -6.13 deg, so the actuator carries about 2.11 x the vertical wheel force."""
    alpha = math.radians(-6.13)
    l, dl = body.actuator(alpha)
    dz = body.params["arm_length"] * math.cos(alpha)
    assert l == pytest.approx(1.049, abs=5e-4)
    assert dl == pytest.approx(-0.475, abs=1e-3)
    assert dz == pytest.approx(1.002, abs=1e-3)
    assert dz / -dl == pytest.approx(2.11, abs=0.01)


def test_hub_velocity_matches_position_derivative(lib):
    """Kinematics: hub velocities (from the Jacobians) = central difference of hub positions
    along a tumbling free-flight trajectory (reference: finite differences, O(h^2))."""
    b = Body(lib, drive_damping=0.0, init_roll_rate=0.3, init_pitch_rate=-0.2,
             init_yaw_rate=0.1, init_vz=1.0, init_arm_rate=0.5)
    x, zero, h = b.initial_state(), np.zeros(NINPUT), 1e-4
    for _ in range(3000):
        b.step(x, zero, 1e-3)
    xm, xp = x.copy(), x.copy()
    b.step(xm, zero, -h)
    b.step(xp, zero, h)
    out, om, op = b.outputs(x), b.outputs(xm), b.outputs(xp)
    for pos, vel in (("hub_x", "hub_vx"), ("hub_z", "hub_vz")):
        fd = (op[OUT[pos]] - om[OUT[pos]]) / (2 * h)
        assert np.allclose(out[OUT[vel]], fd, rtol=0, atol=1e-6)
    fd_len = (op[OUT["act_length"]] - om[OUT["act_length"]]) / (2 * h)
    assert np.allclose(out[OUT["act_rate"]], fd_len, rtol=0, atol=1e-6)


# ============================================================================ 2. static equilibrium

def test_static_loads_carry_the_weight(body):
    """Sum of tire_fz_static = total weight (all seven bodies x g) within 0.1 %."""
    w, f = body.static_forces()
    assert w.sum() == pytest.approx(total_weight(body), rel=1e-3)
    assert np.all(w > 0) and np.all(f > 0)
    # symmetric machine: left = right
    assert np.allclose(w[0::2], w[1::2], rtol=1e-9)


def test_static_inputs_give_zero_acceleration(body):
    """Feeding tire_fz_static and act_force_static back: du/dt ~ 1e-12 (relative to g and to the
    arm's g-level angular acceleration), seat and hub accelerations 0."""
    x = body.initial_state()
    dx, acc = body.derivatives(x, body.static_inputs())
    assert np.abs(dx[12:15]).max() < 1e-11      # m/s2
    assert np.abs(dx[15:24]).max() < 1e-11      # rad/s2
    assert np.allclose(dx[0:3], [body.params["speed"], 0, 0], atol=1e-15)
    out = body.outputs(x, acc)
    for n in ("seat_ax", "seat_ay", "seat_az"):
        assert abs(out[OUT[n]]) < 1e-11
    assert np.abs(out[OUT["hub_az"]]).max() < 1e-11


def test_static_inputs_hold_the_machine_for_2s(body):
    """Constant static inputs, RK4 at 1 ms: at rest for 2 s (drift < 1 mm, angles < 0.01 deg).
    Longer is not possible: with position-independent forces the equilibrium is unstable
    (linearized eigenvalues up to +4.3 1/s, see test_constant_force_equilibrium_is_unstable),
    so round-off of 1e-13 grows by e^(4.3 t)."""
    x0 = body.initial_state()
    x, rec = body.simulate(body.static_inputs(), 2.0, 1e-3,
                           record=("x_cm", "y_cm", "z_cm", "roll", "pitch", "yaw", "arm_angle"))
    t = np.arange(len(rec["x_cm"])) * 1e-3
    assert np.abs(rec["x_cm"] - x0[0] - body.params["speed"] * t).max() < 1e-3
    assert np.abs(rec["z_cm"] - x0[2]).max() < 1e-3
    assert np.abs(rec["y_cm"]).max() < 1e-3
    for n in ("roll", "pitch", "yaw"):
        assert np.degrees(np.abs(rec[n] - rec[n][0]).max()) < 0.01
    assert np.degrees(np.abs(rec["arm_angle"] - rec["arm_angle"][0]).max()) < 0.01


def test_static_equilibrium_on_tire_springs_holds_10s(body):
    """The equilibrium on the linear static tires (k = tire_k_static, c = 0.1 k, zero-order hold
    at 1 ms, actuator forces = act_force_static): 10 s, CoM drift < 1 mm, angles < 0.01 deg."""
    x0 = body.initial_state()
    x, rec = hold_on_springs(body, 10.0, 1e-3, record=("z_cm", "pitch", "roll", "arm_angle"))
    assert abs(x[1]) < 1e-3 and abs(x[2] - x0[2]) < 1e-3
    assert abs(x[0] - x0[0] - 10.0 * body.params["speed"]) < 1e-3
    assert np.abs(rec["z_cm"] - x0[2]).max() < 1e-3
    for n in ("pitch", "roll", "arm_angle"):
        assert np.degrees(np.abs(rec[n] - rec[n][0]).max()) < 0.01


def test_constant_force_equilibrium_is_unstable(body):
    """Documents why the constant-input hold is limited to a few seconds: the Jacobian of the
    dynamics under constant inputs has real eigenvalues > +1 1/s (arm units on constant
    actuator/tire forces and the chassis on constant loads act like inverted pendulums)."""
    x0, u = body.initial_state(), body.static_inputs()
    A = np.zeros((NSTATE, NSTATE))
    for j in range(NSTATE):
        e = np.zeros(NSTATE)
        e[j] = 1e-6
        A[:, j] = (body.derivatives(x0 + e, u)[0] - body.derivatives(x0 - e, u)[0]) / 2e-6
    ev = np.linalg.eigvals(A).real
    assert 1.0 < ev.max() < 10.0


# ============================================================================ 3. free flight

FREE_FLIGHT = dict(drive_damping=0.0, drive_integral_gain=0.0, init_roll_rate=0.3, init_pitch_rate=-0.2,
                   init_yaw_rate=0.1,
                   init_vz=1.0, init_arm_rate=0.5)


@pytest.mark.parametrize("gravity", [9.81, 0.0])
def test_free_flight_conserves_energy_and_angular_momentum(lib, gravity):
    """No tire, actuator or drive forces: energy (kinetic + potential, reference Z = 0) and the
    angular momentum about the system CoM stay within 0.5 % over 10 s (RK4, 1 ms).  With g = 0
    the energy is purely kinetic, the sharper check of the mass matrix."""
    b = Body(lib, gravity=gravity, **FREE_FLIGHT)
    x, rec = b.simulate(np.zeros(NINPUT), 10.0, 1e-3,
                        record=("energy", "angmom_x", "angmom_y", "angmom_z", "arm_angle"))
    E = rec["energy"]
    H = np.stack([rec["angmom_x"], rec["angmom_y"], rec["angmom_z"]], axis=1)
    assert np.abs(E - E[0]).max() <= 5e-3 * abs(E[0])
    H0 = np.linalg.norm(H[0])
    assert np.abs(np.linalg.norm(H, axis=1) - H0).max() <= 5e-3 * H0
    assert np.abs(H - H[0]).max() <= 5e-3 * H0
    # the arms really moved (the test exercises the arm coupling)
    assert np.abs(rec["arm_angle"] - rec["arm_angle"][0]).max() > 0.5


def test_mass_matrix_symmetric_positive_definite(lib):
    """M(q) symmetric (1e-12 relative) and positive definite at random poses."""
    b = Body(lib)
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = b.initial_state()
        x[3:6] = rng.uniform(-1.0, 1.0, 3)
        x[6:12] = rng.uniform(-1.5, 1.5, 6)
        M = b.mass_matrix(x)
        assert np.abs(M - M.T).max() <= 1e-12 * np.abs(M).max()
        assert np.linalg.eigvalsh(M).min() > 0
        # translational block = total mass x identity
        m_tot = b.params["chassis_mass"] + NW * (b.params["arm_mass"] + b.params["wheel_mass"])
        assert np.allclose(M[0:3, 0:3], m_tot * np.eye(3), rtol=1e-12)


# ============================================================================ 4. arms locked

def test_arms_locked_ignores_actuator_forces(lib):
    """arms_locked: arbitrary actuator forces leave every arm at arm_angle_init (rate 0), while
    the chassis still moves under them (the forces are internal to each unit)."""
    b = Body(lib, arms_locked=1, init_arm_rate=0.7)
    x0 = b.initial_state()
    rng = np.random.default_rng(2)
    act = rng.uniform(-2e5, 2e5, 6)
    x, rec = hold_on_springs(b, 1.0, 1e-3, act_force=act, record=("arm_angle", "arm_rate"))
    assert np.all(rec["arm_angle"] == x0[6])
    assert np.all(rec["arm_rate"] == 0.0)
    assert np.all(x[6:12] == x0[6:12])
    # without the lock the same forces move the arms
    free = Body(lib)
    xf, _ = hold_on_springs(free, 0.2, 1e-3, act_force=act)
    assert np.abs(xf[6:12] - x0[6:12]).max() > 1e-3


# ============================================================================ 5. motion ratio

@pytest.mark.parametrize("alpha_deg", [24.8, -6.13, -39.3])
def test_static_actuator_force_from_arm_torque_balance(lib, alpha_deg):
    """Arm torque balance about the pivot (virtual work):
    F_act = (W - m_wheel g - m_arm g c_arm / L) (dz/dalpha) / (-dl/dalpha), within 0.5 %
    (the remainder is the small static pitch)."""
    alpha = math.radians(alpha_deg)
    b = Body(lib, arm_angle_init=alpha)
    p = b.params
    w, f = b.static_forces()
    _, dl = b.actuator(alpha)
    dz = p["arm_length"] * math.cos(alpha)
    g = p["gravity"]
    unsprung = p["wheel_mass"] * g + p["arm_mass"] * g * p["arm_cm_distance"] / p["arm_length"]
    expected = (w - unsprung) * dz / -dl
    assert np.allclose(f, expected, rtol=5e-3)
    # the pure motion ratio without the arm's own weight would be 10-25 % off: gravity matters
    assert np.all(np.abs(w * dz / -dl / f - 1) > 0.05)


def test_actuator_force_increase_equals_wheel_load_change(lib):
    """Motion ratio in the arm torque balance: more payload raises the static wheel loads by dW
    and the static actuator forces by dF = dW (dz/dalpha) / (-dl/dalpha), within 0.5 %
    (two equilibria at the same arm angle; the arm's own weight cancels in the difference)."""
    light, heavy = Body(lib), Body(lib, chassis_mass=default_params()["chassis_mass"] + 3000.0)
    w0, f0 = light.static_forces()
    w1, f1 = heavy.static_forces()
    alpha = light.params["arm_angle_init"]
    _, dl = light.actuator(alpha)
    ratio = light.params["arm_length"] * math.cos(alpha) / -dl
    assert np.allclose((f1 - f0) / (w1 - w0), ratio, rtol=5e-3)
    assert ratio == pytest.approx(2.11, abs=0.01)


# ============================================================================ errors, cost

@pytest.mark.parametrize("name, value", [
    ("arm_length", -1.0), ("arm_length", 0.0), ("chassis_mass", 0.0), ("wheel_mass", -5.0),
    ("arm_mass", 0.0), ("arm_direction_front", 0.5), ("chassis_Ixz", 1e6)])
def test_invalid_parameters_are_rejected_by_name(lib, name, value):
    with pytest.raises(ValueError, match=name):
        Body(lib, **{name: value})


def test_actuator_without_lever_is_rejected(lib):
    """Eye and mount at equal distances and the arm on the mount line: zero actuator length."""
    p = default_params()
    with pytest.raises(ValueError, match="arm_angle_init"):
        Body(lib, arm_eye_distance=0.5, arm_mount_distance=0.5,
             arm_angle_init=p["arm_mount_angle"])


def test_two_instances_are_independent(lib):
    """Reentrancy: two models with different data in one process do not share state."""
    a, b = Body(lib), Body(lib, chassis_mass=15000.0)
    wa, _ = a.static_forces()
    wb, _ = b.static_forces()
    assert wa.sum() == pytest.approx(total_weight(a), rel=1e-9)
    assert wb.sum() == pytest.approx(total_weight(b), rel=1e-9)


def test_derivative_cost(body):
    """One derivative evaluation (assembly + 12 x 12 Cholesky) costs well under 50 us."""
    us = body.lib.body_benchmark_derivatives(body.h, 20000)
    print(f"body_derivatives: {us:.2f} us")
    assert 0 < us < 50


# ============================================================================ the FMU (fmpy)

def test_fmu_holds_static_equilibrium_with_fmpy(fmus, body):
    """fmpy co-simulation, 2 s at 1 ms, static forces as constant inputs: the FMU reports the same
    static loads as body.c and stays at rest (seat accelerations ~0)."""
    from tests.fmu_io import simulate
    w, f = body.static_forces()
    wheels = ["fl", "fr", "ml", "mr", "rl", "rr"]
    inputs = {f"tire_fz_{s}": w[i] for i, s in enumerate(wheels)}
    inputs.update({f"act_force_{s}": f[i] for i, s in enumerate(wheels)})
    outputs = (["z_cm", "pitch", "roll", "seat_az", "seat_ax", "x_cm"]
               + [f"tire_fz_static_{s}" for s in wheels] + [f"arm_angle_{s}" for s in wheels])
    res = simulate(fmus["xt28_body"], 2.0, inputs=inputs, outputs=outputs, parameters={"rolling_resistance": 0.0})
    for i, s in enumerate(wheels):
        assert res[f"tire_fz_static_{s}"][0] == pytest.approx(w[i], rel=1e-12)
        assert np.degrees(np.abs(res[f"arm_angle_{s}"] - res[f"arm_angle_{s}"][0]).max()) < 0.01
    assert np.abs(res["z_cm"] - res["z_cm"][0]).max() < 1e-3
    assert np.degrees(np.abs(res["pitch"] - res["pitch"][0]).max()) < 0.01
    assert np.degrees(np.abs(res["roll"]).max()) < 0.01
    assert np.abs(res["seat_az"]).max() < 1e-6 and np.abs(res["seat_ax"]).max() < 1e-6
    v = body.params["speed"]
    assert res["x_cm"][-1] - res["x_cm"][0] == pytest.approx(v * (res["time"][-1] - res["time"][0]),
                                                             abs=1e-3)


FREE_FLIGHT = {"drive_damping": 0.0, "drive_integral_gain": 0.0, "rolling_resistance": 0.0, "init_roll_rate": 0.3, "init_pitch_rate": -0.2, "init_yaw_rate": 0.1,
               "init_arm_rate": 0.5, "init_vz": 1.0}


def test_fmu_free_flight_conserves_energy_and_angular_momentum_with_fmpy(fmus):
    """The FMU's own `energy` and `angmom_*` outputs, 10 s of free flight under fmpy's master (no tire,
    actuator or drive force, gravity on): both conserved within 0.5 % (they check the whole
    mass matrix)."""
    from tests.fmu_io import simulate
    names = ["energy", "angmom_x", "angmom_y", "angmom_z"]
    res = simulate(fmus["xt28_body"], 10.0, parameters=FREE_FLIGHT, outputs=names)
    assert np.abs(res["energy"] - res["energy"][0]).max() <= 5e-3 * abs(res["energy"][0])
    h = np.stack([res[n] for n in names[1:]], axis=1)
    h0 = np.linalg.norm(h[0])
    assert h0 > 1e3  # a real spin, not a trivially zero momentum
    assert np.abs(h - h[0]).max() <= 5e-3 * h0


def test_fmu_model_exchange_with_fmpy_cvode(fmus, body):
    """The Model Exchange interface (for the linearization to come): fmpy integrates it with CVode;
    at rest under the static forces, and energy-conserving in free flight."""
    import fmpy
    from tests.fmu_io import constant_input
    w, f = body.static_forces()
    wheels = ["fl", "fr", "ml", "mr", "rl", "rr"]
    inputs = {f"tire_fz_{s}": w[i] for i, s in enumerate(wheels)}
    inputs.update({f"act_force_{s}": f[i] for i, s in enumerate(wheels)})
    res = fmpy.simulate_fmu(str(fmus["xt28_body"]), fmi_type="ModelExchange", stop_time=1.0, output_interval=0.01,
                            input=constant_input(inputs, 1.0), output=["z_cm", "pitch", "arm_angle_fl"],
                            start_values={"rolling_resistance": 0.0})
    assert np.abs(res["z_cm"] - res["z_cm"][0]).max() < 1e-6
    assert np.abs(res["arm_angle_fl"] - res["arm_angle_fl"][0]).max() < 1e-6
    res = fmpy.simulate_fmu(str(fmus["xt28_body"]), fmi_type="ModelExchange", stop_time=3.0, output_interval=0.01,
                            start_values=FREE_FLIGHT, relative_tolerance=1e-8, output=["energy"])
    assert np.abs(res["energy"] - res["energy"][0]).max() <= 5e-3 * abs(res["energy"][0])


def test_midpoint_integrator_agrees_with_rk4(fmus):
    """integrator_order = 2 (two derivative evaluations per step) stays within 1e-4 of RK4 over 5 s of
    free flight under fmpy's master: the inputs are held over a step, so the body's motion within a
    step is smooth (measured on passive_iso_f: metrics within 1e-6 .. 6e-5)."""
    from tests.fmu_io import simulate
    names = ["z_cm", "roll", "pitch", "arm_angle_fl"]
    rk4 = simulate(fmus["xt28_body"], 5.0, parameters=FREE_FLIGHT, outputs=names)
    rk2 = simulate(fmus["xt28_body"], 5.0, parameters={**FREE_FLIGHT, "integrator_order": 2}, outputs=names)
    for name in names:
        scale = np.abs(rk4[name]).max()
        assert np.abs(rk2[name] - rk4[name]).max() <= 1e-4 * scale, name
    assert np.abs(rk2["z_cm"] - rk4["z_cm"]).max() > 0.0  # a different integrator really ran


def test_fmu_rejects_a_negative_mass_naming_it(fmus, tmp_path):
    from tests.test_toolchain import _slave
    slave, vr, log = _slave(fmus["xt28_body"], tmp_path)
    try:
        with pytest.raises(Exception):
            slave.setReal([vr["chassis_mass"]], [-100.0])
        assert "chassis_mass" in log.last_error() and "-100" in log.last_error()
    finally:
        slave.freeInstance()


def test_the_first_row_of_a_run_at_travel_speed_reads_no_acceleration(fmus):
    """At the travel speed the equilibrium holds the tires' rolling resistance against the drive
    servo's integral: the set-up's accelerations (row 0 of a run) are 0, like every later row of a
    flat start, not the servo's unbalanced push (0.42 m/s2 forward at the seat)."""
    from orchestrator.config.schema import read_run_config
    from orchestrator.master import Simulator
    from orchestrator.system import build_system

    config, loaded = read_run_config(ROOT / "configs" / "runs" / "static_flat.yaml",
                                     ["components.body.parameters.speed=1.0", "experiment.stop=0.01",
                                      "record.signals=[body.seat_a*, body.hub_az_*]"])
    with Simulator(build_system(config, loaded)) as simulator:
        frame = simulator.run().frame()
    accelerations = [c for c in frame.columns if c.startswith(("body.seat_a", "body.hub_az_"))]
    assert len(accelerations) == 9
    assert np.abs(frame[accelerations].to_numpy()).max() < 1e-6  # m/s2, every row from the first
