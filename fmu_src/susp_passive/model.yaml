name: susp_passive
description: >-
  Passive pendulum-arm suspension: per wheel a linear spring and damper in the quarter-vehicle
  vertical sense (wheel relative to chassis), plus the static preload, turned into the actuator
  force through the arm's motion ratio.
sources: [model.c]
variables:
  - {name: k_front,  type: Real, causality: parameter, unit: N/m, start: "vehicle:suspension_passive.k_front", min: 0.0,
     description: "Vertical spring rate at the front wheels"}
  - {name: k_middle, type: Real, causality: parameter, unit: N/m, start: "vehicle:suspension_passive.k_middle", min: 0.0,
     description: "Vertical spring rate at the middle wheels"}
  - {name: k_rear,   type: Real, causality: parameter, unit: N/m, start: "vehicle:suspension_passive.k_rear", min: 0.0,
     description: "Vertical spring rate at the rear wheels"}
  - {name: c_front,  type: Real, causality: parameter, unit: N.s/m, start: "vehicle:suspension_passive.c_front", min: 0.0,
     description: "Vertical damping at the front wheels"}
  - {name: c_middle, type: Real, causality: parameter, unit: N.s/m, start: "vehicle:suspension_passive.c_middle", min: 0.0,
     description: "Vertical damping at the middle wheels"}
  - {name: c_rear,   type: Real, causality: parameter, unit: N.s/m, start: "vehicle:suspension_passive.c_rear", min: 0.0,
     description: "Vertical damping at the rear wheels"}
  - {name: arm_length, type: Real, causality: parameter, unit: m, start: "vehicle:arm.length", min: 1.0e-3,
     description: "Pivot to wheel centre"}
  - {name: arm_eye_distance, type: Real, causality: parameter, unit: m, start: "vehicle:arm.eye_distance", min: 1.0e-3,
     description: "Pivot to the actuator eye on the arm"}
  - {name: arm_mount_distance, type: Real, causality: parameter, unit: m, start: "vehicle:arm.mount_distance", min: 1.0e-3,
     description: "Pivot to the actuator mount on the chassis"}
  - {name: arm_mount_angle, type: Real, causality: parameter, unit: rad, start: "vehicle:arm.mount_angle",
     description: "Angle gamma0 of the actuator law"}
  - {name: arm_mean_angle, type: Real, causality: parameter, unit: rad, start: "vehicle:arm.mean_angle",
     description: "Arm angle at which the spring is at its static length"}
  - {name: arm_angle, per_wheel: true, type: Real, causality: input, unit: rad, start: "vehicle:arm.mean_angle",
     description: "Arm angle from the body"}
  - {name: arm_rate, per_wheel: true, type: Real, causality: input, unit: rad/s, start: 0.0,
     description: "Arm angular rate from the body"}
  - {name: act_force_static, per_wheel: true, type: Real, causality: input, unit: N, start: 0.0,
     description: "Actuator force that holds the static equilibrium (from the body)"}
  - {name: act_force, per_wheel: true, type: Real, causality: output, unit: N,
     depends: [arm_angle, arm_rate, act_force_static],
     description: "Force along the actuator, positive pushing"}
  - {name: stroke_z, per_wheel: true, type: Real, causality: output, unit: m,
     depends: [arm_angle],
     description: "Wheel travel relative to the chassis from the mean arm position, up positive (z_u - z_s)"}
