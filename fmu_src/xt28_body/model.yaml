# XT28 vehicle body, non-linear 12 DOF : chassis (6 DOF, large rotations) and six
# pendulum-arm units (arm + wheel), numeric Newton-Euler/Kane assembly in body.c (see body.h).
# Parameter order here = enum BodyParam in body.h (model.c maps them by name).
name: xt28_body
description: >-
  XT28 forwarder body: chassis with six pendulum arms (12 DOF, large rotations), actuator forces
  along the actuators and tire forces at the hubs as inputs; starts in static equilibrium.
model_exchange: true
sources: [body.c, model.c]
variables:
  - {name: chassis_mass, type: Real, causality: parameter, variability: fixed, unit: kg, start: "vehicle:chassis.mass", min: 1.0e-3,
     description: "Chassis (sprung) mass incl. payload"}
  - {name: chassis_cm_x, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:chassis.cm_x",
     description: "Chassis CoM x in the design pose (from the front axle)"}
  - {name: chassis_cm_z, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:chassis.cm_z",
     description: "Chassis CoM height in the design pose"}
  - {name: chassis_Ixx, type: Real, causality: parameter, variability: fixed, unit: kg.m2, start: "vehicle:chassis.Ixx", min: 1.0e-3,
     description: "Chassis inertia about x through its CoM"}
  - {name: chassis_Iyy, type: Real, causality: parameter, variability: fixed, unit: kg.m2, start: "vehicle:chassis.Iyy", min: 1.0e-3,
     description: "Chassis inertia about y through its CoM"}
  - {name: chassis_Izz, type: Real, causality: parameter, variability: fixed, unit: kg.m2, start: "vehicle:chassis.Izz", min: 1.0e-3,
     description: "Chassis inertia about z through its CoM"}
  - {name: chassis_Ixz, type: Real, causality: parameter, variability: fixed, unit: kg.m2, start: "vehicle:chassis.Ixz",
     description: "Tensor entry I[0][2] = I[2][0] (= -sum m dx dz)"}
  - {name: axle_x_front, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:layout.axle_x_front",
     description: "Front axle x in the design pose"}
  - {name: axle_x_middle, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:layout.axle_x_middle",
     description: "Middle axle x in the design pose"}
  - {name: axle_x_rear, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:layout.axle_x_rear",
     description: "Rear axle x in the design pose"}
  - {name: track, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:layout.track", min: 1.0e-3,
     description: "Left-right wheel distance"}
  - {name: arm_length, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:arm.length", min: 1.0e-3,
     description: "Pivot to wheel centre"}
  - {name: arm_eye_distance, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:arm.eye_distance", min: 1.0e-3,
     description: "Pivot to the actuator eye on the arm (a)"}
  - {name: arm_mount_distance, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:arm.mount_distance", min: 1.0e-3,
     description: "Pivot to the actuator mount on the chassis (b)"}
  - {name: arm_mount_angle, type: Real, causality: parameter, variability: fixed, unit: rad, start: "vehicle:arm.mount_angle",
     description: "gamma0 of l^2 = a^2 + b^2 - 2ab cos(gamma0 - alpha)"}
  - {name: arm_mean_angle, type: Real, causality: parameter, variability: fixed, unit: rad, start: "vehicle:arm.mean_angle", min: -1.5, max: 1.5,
     description: "Arm angle of the design pose"}
  - {name: arm_direction_front, type: Real, causality: parameter, variability: fixed, unit: 1, start: "vehicle:arm.direction_front", min: -1.0, max: 1.0,
     description: "+1 wheel ahead of the pivot, -1 behind (front arms)"}
  - {name: arm_direction_middle, type: Real, causality: parameter, variability: fixed, unit: 1, start: "vehicle:arm.direction_middle", min: -1.0, max: 1.0,
     description: "+1 wheel ahead of the pivot, -1 behind (middle arms)"}
  - {name: arm_direction_rear, type: Real, causality: parameter, variability: fixed, unit: 1, start: "vehicle:arm.direction_rear", min: -1.0, max: 1.0,
     description: "+1 wheel ahead of the pivot, -1 behind (rear arms)"}
  - {name: arm_mass, type: Real, causality: parameter, variability: fixed, unit: kg, start: "vehicle:arm.mass", min: 1.0e-3,
     description: "Mass of one pendulum arm"}
  - {name: arm_cm_distance, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:arm.cm_distance", min: 0.0,
     description: "Pivot to the arm's CoM along the arm"}
  - {name: arm_inertia_along, type: Real, causality: parameter, variability: fixed, unit: kg.m2, start: "vehicle:arm.inertia_along", min: 0.0,
     description: "Arm inertia about its own axis (through its CoM)"}
  - {name: arm_inertia_lateral, type: Real, causality: parameter, variability: fixed, unit: kg.m2, start: "vehicle:arm.inertia_lateral", min: 0.0,
     description: "Arm inertia about the lateral (pivot) axis through its CoM"}
  - {name: arm_inertia_normal, type: Real, causality: parameter, variability: fixed, unit: kg.m2, start: "vehicle:arm.inertia_normal", min: 0.0,
     description: "Arm inertia about the normal axis through its CoM"}
  - {name: wheel_mass, type: Real, causality: parameter, variability: fixed, unit: kg, start: "vehicle:wheel.mass", min: 1.0e-3,
     description: "Rim + tire mass (point mass at the hub)"}
  - {name: wheel_inertia_diameter, type: Real, causality: parameter, variability: fixed, unit: kg.m2, start: "vehicle:wheel.inertia_diameter", min: 0.0,
     description: "Wheel inertia about a diameter (spin inertia is not modelled: spin is free)"}
  - {name: underside_below_pivot, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:arm.underside_below_pivot",
     description: "Chassis underside below the arm pivot (clearance = pivot Z - this)"}
  - {name: design_hub_height, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:tire.design_hub_height", min: 0.0,
     description: "Hub height of the design pose"}
  - {name: tire_k_static, type: Real, causality: parameter, variability: fixed, unit: N/m, start: "vehicle:tire.stiffness", min: 1.0e-3,
     description: "Linear tire stiffness used only to place the initial equilibrium"}
  - {name: tire_r0, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:tire.unloaded_radius", min: 1.0e-3,
     description: "Unloaded tire radius used only to place the initial equilibrium"}
  - {name: seat_x, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:seat.x",
     description: "Seat point x in the design pose"}
  - {name: seat_y, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:seat.y",
     description: "Seat point y in the design pose"}
  - {name: seat_z, type: Real, causality: parameter, variability: fixed, unit: m, start: "vehicle:seat.z",
     description: "Seat point z in the design pose"}
  - {name: speed, type: Real, causality: parameter, variability: fixed, unit: m/s, start: "vehicle:drive.speed_iso",
     description: "Travel speed: initial X velocity and drive servo set point"}
  - {name: drive_damping, type: Real, causality: parameter, variability: fixed, unit: N.s/m, start: "vehicle:drive.servo_damping", min: 0.0,
     description: "Drive speed-servo gain: F = -c (vX - speed) - k_i q_drive along chassis x, shared by the 6 hubs"}
  - {name: drive_integral_gain, type: Real, causality: parameter, variability: fixed, unit: N/m, start: "vehicle:drive.servo_integral_gain", min: 0.0,
     description: "Drive speed-servo integral gain k_i on q_drive, the integral of (vX - speed): holds the mean speed against rolling resistance"}
  - {name: gravity, type: Real, causality: parameter, variability: fixed, unit: m/s2, start: "vehicle:environment.gravity", min: 0.0,
     description: "Gravitational acceleration (along -Z)"}
  - {name: arm_angle_init, type: Real, causality: parameter, variability: fixed, unit: rad, start: "vehicle:arm.mean_angle", min: -1.5, max: 1.5,
     description: "Initial angle of every arm (static equilibrium placement)"}
  - {name: init_roll_rate, type: Real, causality: parameter, variability: fixed, unit: rad/s, start: 0.0,
     description: "Initial chassis angular velocity, x component (test parameter)"}
  - {name: init_pitch_rate, type: Real, causality: parameter, variability: fixed, unit: rad/s, start: 0.0,
     description: "Initial chassis angular velocity, y component (test parameter)"}
  - {name: init_yaw_rate, type: Real, causality: parameter, variability: fixed, unit: rad/s, start: 0.0,
     description: "Initial chassis angular velocity, z component (test parameter)"}
  - {name: init_vz, type: Real, causality: parameter, variability: fixed, unit: m/s, start: 0.0,
     description: "Initial vertical CoM velocity (test parameter)"}
  - {name: init_arm_rate, type: Real, causality: parameter, variability: fixed, unit: rad/s, start: 0.0,
     description: "Initial rate of every arm (test parameter; 0 when arms_locked)"}
  - {name: relaxation_rate, type: Real, causality: parameter, variability: fixed, unit: 1/s, start: 0.0, min: 0.0,
     description: "Static-solve aid, 0 for dynamics: mass-proportional damping du/dt -= r u on every generalized speed (a dashpot to the ground on each body, in proportion to its mass). Velocities vanish at rest, so every equilibrium is unchanged; the optimizer's slope test uses it to settle in a fraction of the time"}
  - {name: rolling_resistance, type: Real, causality: parameter, variability: fixed, unit: "1", start: "vehicle:tire.rolling_resistance", min: 0.0, max: 1.0,
     description: "The tires' rolling resistance coefficient (bound to the tire's): the machine starts in equilibrium at speed, the drive holding it"}
  - {name: rolling_speed, type: Real, causality: parameter, variability: fixed, unit: m/s, start: "vehicle:tire.rolling_speed", min: 1.0e-6,
     description: "Speed below which the tires' rolling resistance fades (bound to the tire's)"}
  - {name: integrator_order, type: Integer, causality: parameter, variability: fixed, start: 4, min: 2, max: 4,
     description: "Internal integrator: 4 = classic RK4 (default), 2 = explicit midpoint rule (two derivative evaluations per substep instead of four; the inputs are held over a step, so the body's own motion within 1 ms is smooth and order 2 is accurate enough for optimization runs; 3 is refused)"}
  - {name: substeps, type: Integer, causality: parameter, variability: fixed, start: 1, min: 1, max: 10000,
     description: "RK4 steps per communication step (inputs held)"}
  - {name: arms_locked, type: Boolean, causality: parameter, variability: fixed, start: false,
     description: "Unsuspended machine: every arm stays at arm_angle_init"}
  # ---- inputs
  - {name: act_force, per_wheel: true, type: Real, causality: input, unit: N, start: 0.0,
     description: "Force along the actuator, positive pushing (extending)"}
  - {name: tire_fx, per_wheel: true, type: Real, causality: input, unit: N, start: 0.0,
     description: "Tire force on the hub, global X component"}
  - {name: tire_fy, per_wheel: true, type: Real, causality: input, unit: N, start: 0.0,
     description: "Tire force on the hub, global Y component"}
  - {name: tire_fz, per_wheel: true, type: Real, causality: input, unit: N, start: 0.0,
     description: "Tire force on the hub, global Z component"}
  - {name: tire_mx, per_wheel: true, type: Real, causality: input, unit: N.m, start: 0.0,
     description: "Moment of the ground's forces about the hub, global X component (the part along the wheel's spin axis only turns the free wheel)"}
  - {name: tire_my, per_wheel: true, type: Real, causality: input, unit: N.m, start: 0.0,
     description: "Moment of the ground's forces about the hub, global Y component"}
  - {name: tire_mz, per_wheel: true, type: Real, causality: input, unit: N.m, start: 0.0,
     description: "Moment of the ground's forces about the hub, global Z component"}
  # ---- outputs (none depends on an input: accelerations come from the last derivative evaluation)
  - {name: seat_ax, type: Real, causality: output, unit: m/s2, description: "Seat specific force, chassis x, minus its static value"}
  - {name: seat_ay, type: Real, causality: output, unit: m/s2, description: "Seat specific force, chassis y, minus its static value"}
  - {name: seat_az, type: Real, causality: output, unit: m/s2, description: "Seat specific force, chassis z, minus its static value"}
  - {name: x_cm, type: Real, causality: output, unit: m, description: "Chassis CoM, global X"}
  - {name: y_cm, type: Real, causality: output, unit: m, description: "Chassis CoM, global Y"}
  - {name: z_cm, type: Real, causality: output, unit: m, description: "Chassis CoM, global Z"}
  - {name: z_cm_rate, type: Real, causality: output, unit: m/s, description: "Chassis CoM vertical velocity"}
  - {name: roll, type: Real, causality: output, unit: rad, description: "Roll angle (ZYX Tait-Bryan)"}
  - {name: pitch, type: Real, causality: output, unit: rad, description: "Pitch angle (ZYX Tait-Bryan)"}
  - {name: yaw, type: Real, causality: output, unit: rad, description: "Yaw angle (ZYX Tait-Bryan)"}
  - {name: roll_rate, type: Real, causality: output, unit: rad/s, description: "Chassis angular velocity, chassis x (gyro)"}
  - {name: pitch_rate, type: Real, causality: output, unit: rad/s, description: "Chassis angular velocity, chassis y (gyro)"}
  - {name: yaw_rate, type: Real, causality: output, unit: rad/s, description: "Chassis angular velocity, chassis z (gyro)"}
  - {name: energy, type: Real, causality: output, on_demand: true, unit: J, description: "Kinetic + gravitational potential energy of all seven bodies"}
  - {name: angmom_x, type: Real, causality: output, on_demand: true, unit: kg.m2/s, description: "Angular momentum about the system CoM, global X"}
  - {name: angmom_y, type: Real, causality: output, on_demand: true, unit: kg.m2/s, description: "Angular momentum about the system CoM, global Y"}
  - {name: angmom_z, type: Real, causality: output, on_demand: true, unit: kg.m2/s, description: "Angular momentum about the system CoM, global Z"}
  - {name: hub_x, per_wheel: true, type: Real, causality: output, unit: m, description: "Hub (wheel centre) global X"}
  - {name: hub_y, per_wheel: true, type: Real, causality: output, unit: m, description: "Hub global Y"}
  - {name: hub_z, per_wheel: true, type: Real, causality: output, unit: m, description: "Hub global Z"}
  - {name: hub_vx, per_wheel: true, type: Real, causality: output, unit: m/s, description: "Hub global X velocity"}
  - {name: hub_vy, per_wheel: true, type: Real, causality: output, unit: m/s, description: "Hub global Y velocity"}
  - {name: hub_vz, per_wheel: true, type: Real, causality: output, unit: m/s, description: "Hub global Z velocity"}
  - {name: wheel_heading, per_wheel: true, type: Real, causality: output, unit: rad, description: "Heading of the wheel plane: angle of its forward direction from global X about Z (the chassis yaw; the wheels do not steer)"}
  - {name: wheel_roll_rate, per_wheel: true, type: Real, causality: output, unit: rad/s, description: "Angular velocity of the wheel carrier (spin excluded) about the horizontal heading axis: the ground point below the hub moves laterally at hub_v + wheel_roll_rate x (hub height above it)"}
  - {name: hub_az, per_wheel: true, type: Real, causality: output, unit: m/s2, description: "Hub global vertical acceleration"}
  - {name: arm_angle, per_wheel: true, type: Real, causality: output, unit: rad, description: "Arm angle (positive lifts the wheel towards the chassis)"}
  - {name: arm_rate, per_wheel: true, type: Real, causality: output, unit: rad/s, description: "Arm angular rate"}
  - {name: act_length, per_wheel: true, type: Real, causality: output, unit: m, description: "Actuator length"}
  - {name: act_rate, per_wheel: true, type: Real, causality: output, unit: m/s, description: "Actuator extension rate"}
  - {name: chassis_vz, per_wheel: true, type: Real, causality: output, unit: m/s, description: "Global vertical velocity of the chassis point at the wheel's design x/y and pivot height"}
  - {name: clearance, per_wheel: true, type: Real, causality: output, unit: m, description: "Pivot global Z minus underside_below_pivot"}
  - {name: tire_fz_static, per_wheel: true, type: Real, causality: output, unit: N, description: "Static-equilibrium tire load"}
  - {name: act_force_static, per_wheel: true, type: Real, causality: output, unit: N, description: "Static-equilibrium actuator force"}
  # ---- continuous states (order = the state vector of body.h)
  - {name: q_x, type: Real, causality: local, unit: m, state: true, description: "Chassis CoM global X"}
  - {name: q_y, type: Real, causality: local, unit: m, state: true, description: "Chassis CoM global Y"}
  - {name: q_z, type: Real, causality: local, unit: m, state: true, description: "Chassis CoM global Z"}
  - {name: q_yaw, type: Real, causality: local, unit: rad, state: true, description: "Yaw"}
  - {name: q_pitch, type: Real, causality: local, unit: rad, state: true, description: "Pitch"}
  - {name: q_roll, type: Real, causality: local, unit: rad, state: true, description: "Roll"}
  - {name: q_arm, per_wheel: true, type: Real, causality: local, unit: rad, state: true, description: "Arm angle"}
  - {name: u_vx, type: Real, causality: local, unit: m/s, state: true, description: "Chassis CoM velocity, global X"}
  - {name: u_vy, type: Real, causality: local, unit: m/s, state: true, description: "Chassis CoM velocity, global Y"}
  - {name: u_vz, type: Real, causality: local, unit: m/s, state: true, description: "Chassis CoM velocity, global Z"}
  - {name: u_wx, type: Real, causality: local, unit: rad/s, state: true, description: "Chassis angular velocity, chassis x"}
  - {name: u_wy, type: Real, causality: local, unit: rad/s, state: true, description: "Chassis angular velocity, chassis y"}
  - {name: u_wz, type: Real, causality: local, unit: rad/s, state: true, description: "Chassis angular velocity, chassis z"}
  - {name: u_arm, per_wheel: true, type: Real, causality: local, unit: rad/s, state: true, description: "Arm rate"}
  - {name: q_drive, type: Real, causality: local, unit: m, state: true, description: "Drive servo: integral of (vX - speed)"}
