"""The EGH / L-EGH law and the pendulum-arm kinematics, line for line as fmu_src/common/egh_law.h and
fmu_src/common/pendulum_arm.h (read those for the physics and the sign conventions).

Every expression keeps the C code's operand order and grouping: IEEE double arithmetic is not
associative, and the FMU must give the same time series as susp_active, so `a * b * c` here is
`(a * b) * c` as in C, and `-a * b` is `(-a) * b`. math.sin/cos/exp/sqrt are the C library's.
"""

from __future__ import annotations

from math import cos, exp, sin, sqrt


# ---- pendulum_arm.h ------------------------------------------------------------------------------

def arm_actuator_length(eye: float, mount: float, gamma0: float, alpha: float) -> float:
    a, b = eye, mount
    return sqrt(a * a + b * b - 2.0 * a * b * cos(gamma0 - alpha))


def arm_actuator_lever(eye: float, mount: float, gamma0: float, alpha: float) -> float:
    a, b = eye, mount
    return -a * b * sin(gamma0 - alpha) / arm_actuator_length(eye, mount, gamma0, alpha)


def arm_vertical_lever(length: float, alpha: float) -> float:
    return length * cos(alpha)


def arm_actuator_force_from_vertical(geometry: tuple, alpha: float, fz: float) -> float:
    length, eye, mount, gamma0 = geometry
    return -fz * arm_vertical_lever(length, alpha) / arm_actuator_lever(eye, mount, gamma0, alpha)


def arm_vertical_force_from_actuator(geometry: tuple, alpha: float, f_act: float) -> float:
    length, eye, mount, gamma0 = geometry
    return -f_act * arm_actuator_lever(eye, mount, gamma0, alpha) / arm_vertical_lever(length, alpha)


# ---- egh_law.h -----------------------------------------------------------------------------------

def egh_force(b_s: float, b_g: float, k_g: float, b_p: float, k_c: float, k_l: float,
              zs_rate: float, zu_rate: float, zu_minus_zr: float, zs_minus_zu: float,
              pitch: float, roll: float, lever_x: float, lever_y: float, levelled: bool) -> float:
    """F_ctrl [N], vertical, pushing sprung and unsprung apart (egh_force in egh_law.h)."""
    f = (-b_s * zs_rate
         + b_g * zu_rate + k_g * zu_minus_zr
         - b_p * (zs_rate - zu_rate)
         - k_c * zs_minus_zu)
    if levelled:
        f += k_l * (lever_x * sin(pitch) + lever_y * sin(roll))
    return f


def lag_decay(h: float, tau: float) -> float:
    """Exact discretization of y' = (u - y) / tau under u held over h: y <- u + (y - u) decay."""
    return exp(-h / tau) if tau > 0.0 else 0.0


def lag_advance(y: float, u: float, decay: float) -> float:
    return u + (y - u) * decay


def tire_force_estimate(m_u: float, hub_az: float, f_susp_z: float, gravity: float) -> float:
    """m_u zu'' + F_susp,z + m_u g (thesis Eq. 30/32)."""
    return m_u * hub_az + f_susp_z + m_u * gravity
