# Test fixture: one corner (wheel fl) of the XT28 as a two-mass quarter vehicle, with the XT28 body's
# interface names for wheel fl, so the real tire_point and susp_passive FMUs couple to it unchanged
# (their other five wheels stay unconnected at their start values). Vertical motion only, up
# positive:   m_s z_s'' = F_z - m_s g,   m_u z_u'' = tire_fz_fl - F_z - m_u g,
# with F_z the vertical force equivalent (by virtual work, pendulum_arm.h) to act_force_fl at the arm
# angle alpha = asin(sin alpha0 + (z_u - z_s) / L). Co-Simulation only; RK4, inputs held.
name: quarter_body
description: >-
  Quarter-vehicle test fixture with the XT28 body's interface for wheel fl: a sprung and an unsprung
  mass moving vertically, joined by the pendulum arm's actuator (virtual-work motion ratio).
model_exchange: false
sources: [model.c]
variables:
  # ---- parameters
  - {name: sprung_mass, type: Real, causality: parameter, unit: kg, start: "vehicle:quarter_vehicle.sprung_mass", min: 1.0e-3,
     description: "Sprung mass m_s; default the per-wheel share of the chassis, xt28 chassis.mass / 6 = 21990 / 6 (estimate: the real share differs per axle)"}
  - {name: arm_mass, type: Real, causality: parameter, unit: kg, start: "vehicle:arm.mass", min: 1.0e-3,
     description: "Pendulum-arm mass, moving with the wheel (unsprung mass m_u = arm_mass + wheel_mass)"}
  - {name: wheel_mass, type: Real, causality: parameter, unit: kg, start: "vehicle:wheel.mass", min: 1.0e-3,
     description: "Rim + tire mass (unsprung mass m_u = arm_mass + wheel_mass)"}
  - {name: arm_length, type: Real, causality: parameter, unit: m, start: "vehicle:arm.length", min: 1.0e-3,
     description: "Pivot to wheel centre L"}
  - {name: arm_eye_distance, type: Real, causality: parameter, unit: m, start: "vehicle:arm.eye_distance", min: 1.0e-3,
     description: "Pivot to the actuator eye on the arm (a)"}
  - {name: arm_mount_distance, type: Real, causality: parameter, unit: m, start: "vehicle:arm.mount_distance", min: 1.0e-3,
     description: "Pivot to the actuator mount on the chassis (b)"}
  - {name: arm_mount_angle, type: Real, causality: parameter, unit: rad, start: "vehicle:arm.mount_angle",
     description: "gamma0 of l^2 = a^2 + b^2 - 2ab cos(gamma0 - alpha)"}
  - {name: arm_mean_angle, type: Real, causality: parameter, unit: rad, start: "vehicle:arm.mean_angle", min: -1.5, max: 1.5,
     description: "Arm angle alpha0 at the static equilibrium"}
  - {name: tire_k_static, type: Real, causality: parameter, unit: N/m, start: "vehicle:tire.stiffness", min: 1.0e-3,
     description: "Linear tire stiffness used only to place the initial equilibrium"}
  - {name: tire_r0, type: Real, causality: parameter, unit: m, start: "vehicle:tire.unloaded_radius", min: 1.0e-3,
     description: "Unloaded tire radius used only to place the initial equilibrium"}
  - {name: gravity, type: Real, causality: parameter, unit: m/s2, start: "vehicle:environment.gravity", min: 0.0,
     description: "Gravitational acceleration (along -Z)"}
  - {name: speed, type: Real, causality: parameter, unit: m/s, start: "vehicle:drive.speed_iso",
     description: "Forward speed: hub_x_fl = x0 + speed t, hub_vx_fl = speed"}
  - {name: x0, type: Real, causality: parameter, unit: m, start: 0.0,
     description: "Hub x at time 0"}
  - {name: substeps, type: Integer, causality: parameter, start: 4, min: 1, max: 10000,
     description: "RK4 steps per communication step (inputs held)"}
  # ---- inputs
  - {name: act_force_fl, type: Real, causality: input, unit: N, start: 0.0,
     description: "Force along the actuator, positive pushing (extending)"}
  - {name: tire_fz_fl, type: Real, causality: input, unit: N, start: 0.0,
     description: "Tire force on the hub, global Z"}
  # ---- outputs (none depends on an input: accelerations come from the end of the last step)
  - {name: hub_x_fl, type: Real, causality: output, unit: m, description: "Hub global X (x0 + speed t)"}
  - {name: hub_z_fl, type: Real, causality: output, unit: m, description: "Hub global Z (equilibrium height + z_u)"}
  - {name: hub_vx_fl, type: Real, causality: output, unit: m/s, description: "Hub global X velocity (speed)"}
  - {name: hub_vz_fl, type: Real, causality: output, unit: m/s, description: "Hub global Z velocity"}
  - {name: hub_az_fl, type: Real, causality: output, unit: m/s2, description: "Hub vertical acceleration"}
  - {name: arm_angle_fl, type: Real, causality: output, unit: rad, description: "Arm angle asin(sin alpha0 + (z_u - z_s)/L)"}
  - {name: arm_rate_fl, type: Real, causality: output, unit: rad/s, description: "Arm rate (z_u' - z_s') / (L cos alpha)"}
  - {name: act_force_static_fl, type: Real, causality: output, unit: N, description: "Actuator force equivalent to m_s g at alpha0"}
  - {name: tire_fz_static_fl, type: Real, causality: output, unit: N, description: "Static tire load (m_s + m_u) g"}
  - {name: chassis_vz_fl, type: Real, causality: output, unit: m/s, description: "Sprung vertical velocity at the unit (= vz_s; the XT28 body's chassis_vz_fl, the controllers' sky-hook sensor)"}
  - {name: z_s, type: Real, causality: output, unit: m, description: "Sprung-mass displacement from the static equilibrium"}
  - {name: vz_s, type: Real, causality: output, unit: m/s, description: "Sprung-mass vertical velocity"}
  - {name: az_s, type: Real, causality: output, unit: m/s2, description: "Sprung-mass vertical acceleration"}
  - {name: z_u, type: Real, causality: output, unit: m, description: "Unsprung-mass displacement from the static equilibrium"}
  # ---- state (displacements from the static equilibrium and velocities)
  - {name: q_s, type: Real, causality: local, unit: m, description: "State: sprung displacement"}
  - {name: q_u, type: Real, causality: local, unit: m, description: "State: unsprung displacement"}
  - {name: v_s, type: Real, causality: local, unit: m/s, description: "State: sprung velocity"}
  - {name: v_u, type: Real, causality: local, unit: m/s, description: "State: unsprung velocity"}
