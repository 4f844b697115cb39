name: tire_envelope
description: >-
  Enveloping tire for each of the six wheels (the role FTire has in Baez 2014): the tandem cam model
  of Schmeitz (2004) with circular cams of the unloaded radius, its two cams widened to a row of
  five strips that tile the contact length at the nominal load (their centres over 0.8 x it),
  weighted by a parabolic contact pressure. The cams' heights come from the road (the profile as a
  disc of the tire's radius sees it); their weighted mean and slope give the effective road plane,
  on which the contact law of tire_point acts (docs/tires.md). In the rigid limit it rolls like a
  rigid wheel.
model_exchange: true
sources: [model.c]
variables:
  - {name: stiffness, type: Real, causality: parameter, unit: N/m, start: "vehicle:tire.stiffness", min: 1.0,
     description: "Stiffness along the ground normal (thesis Appendix B: 1597.437 N/mm)"}
  - {name: damping, type: Real, causality: parameter, unit: N.s/m, start: "vehicle:tire.damping", min: 0.0,
     description: "Damping along the ground normal (thesis 4.1.4: 0.1 k in SI)"}
  - {name: damping_onset, type: Real, causality: parameter, unit: m, start: "vehicle:tire.damping_onset", min: 1.0e-6,
     description: "The damper fades in linearly over this first compression, so a landing wheel's force starts at 0"}
  - {name: unloaded_radius, type: Real, causality: parameter, unit: m, start: "vehicle:tire.unloaded_radius", min: 0.01,
     description: "Radius of the unloaded, inflated tire (thesis Appendix B: 724.86 mm)"}
  - {name: lateral_stiffness, type: Real, causality: parameter, unit: N/m, start: "vehicle:tire.lateral_stiffness", min: 1.0,
     description: "c_y: lateral stiffness of the contact point against the wheel"}
  - {name: lateral_damping, type: Real, causality: parameter, unit: N.s/m, start: "vehicle:tire.lateral_damping", min: 0.0,
     description: "d_y: lateral damping of the contact point against the wheel"}
  - {name: cornering_coefficient, type: Real, causality: parameter, unit: 1/rad, start: "vehicle:tire.cornering_coefficient", min: 1.0e-3,
     description: "Cornering stiffness per unit normal force: C = c_alpha F_n; relaxation length C / c_y"}
  - {name: friction, type: Real, causality: parameter, unit: "1", start: "vehicle:tire.friction", min: 1.0e-3,
     description: "Friction coefficient mu: |F_y| <= mu F_n"}
  - {name: rolling_resistance, type: Real, causality: parameter, unit: "1", start: "vehicle:tire.rolling_resistance", min: 0.0, max: 1.0,
     description: "Rolling resistance coefficient f_r: F_x = -f_r F_n tanh(V / rolling_speed)"}
  - {name: rolling_speed, type: Real, causality: parameter, unit: m/s, start: "vehicle:tire.rolling_speed", min: 1.0e-6,
     description: "Speed below which the rolling resistance fades (it is zero at rest)"}
  - {name: tandem_ratio, type: Real, causality: parameter, unit: "1", start: "vehicle:tire.tandem_ratio", min: 0.0, max: 2.0,
     description: "Length of the row of cams over the contact length 2a"}
  - {name: nominal_load, type: Real, causality: parameter, unit: N, start: "vehicle:tire.nominal_load", min: 1.0,
     description: "Load at which the contact length that sets the distance between the cams is taken"}
  - {name: contact_length_sqrt, type: Real, causality: parameter, unit: "1", start: "vehicle:tire.contact_length_sqrt", min: 0.0,
     description: "q1 of the contact half-length a = r0 (q1 sqrt(rho / r0) + q2 rho / r0)"}
  - {name: contact_length_linear, type: Real, causality: parameter, unit: "1", start: "vehicle:tire.contact_length_linear", min: 0.0,
     description: "q2 of the contact half-length a = r0 (q1 sqrt(rho / r0) + q2 rho / r0)"}
  - {name: hub_z, per_wheel: true, type: Real, causality: input, unit: m, start: 0.72486,
     description: "Hub centre height, global Z"}
  - {name: hub_vx, per_wheel: true, type: Real, causality: input, unit: m/s, start: 0.0,
     description: "Hub velocity, global X"}
  - {name: hub_vy, per_wheel: true, type: Real, causality: input, unit: m/s, start: 0.0,
     description: "Hub velocity, global Y"}
  - {name: hub_vz, per_wheel: true, type: Real, causality: input, unit: m/s, start: 0.0,
     description: "Hub velocity, global Z"}
  - {name: wheel_heading, per_wheel: true, type: Real, causality: input, unit: rad, start: 0.0,
     description: "Heading of the wheel plane from global X about Z"}
  - {name: wheel_roll_rate, per_wheel: true, type: Real, causality: input, unit: rad/s, start: 0.0,
     description: "Angular velocity of the wheel carrier about the heading axis (moves the contact point sideways)"}
  - {name: cam_z_0, per_wheel: true, type: Real, causality: input, unit: m, start: 0.0,
     description: "Height of cam 0 of 5: the mean over its strip (cam_base / 4 wide, centred at hub_x + (0/4 - 1) cam_half_base) of the lowest point of a disc of the unloaded radius resting on the road"}
  - {name: cam_dzdx_0, per_wheel: true, type: Real, causality: input, unit: "1", start: 0.0,
     description: "Slope of cam 0's height along x (the envelope's change across the strip over its width)"}
  - {name: cam_z_1, per_wheel: true, type: Real, causality: input, unit: m, start: 0.0,
     description: "Height of cam 1 of 5: the mean over its strip (cam_base / 4 wide, centred at hub_x + (2/4 - 1) cam_half_base) of the lowest point of a disc of the unloaded radius resting on the road"}
  - {name: cam_dzdx_1, per_wheel: true, type: Real, causality: input, unit: "1", start: 0.0,
     description: "Slope of cam 1's height along x (the envelope's change across the strip over its width)"}
  - {name: cam_z_2, per_wheel: true, type: Real, causality: input, unit: m, start: 0.0,
     description: "Height of cam 2 of 5: the mean over its strip (cam_base / 4 wide, centred at hub_x + (4/4 - 1) cam_half_base) of the lowest point of a disc of the unloaded radius resting on the road"}
  - {name: cam_dzdx_2, per_wheel: true, type: Real, causality: input, unit: "1", start: 0.0,
     description: "Slope of cam 2's height along x (the envelope's change across the strip over its width)"}
  - {name: cam_z_3, per_wheel: true, type: Real, causality: input, unit: m, start: 0.0,
     description: "Height of cam 3 of 5: the mean over its strip (cam_base / 4 wide, centred at hub_x + (6/4 - 1) cam_half_base) of the lowest point of a disc of the unloaded radius resting on the road"}
  - {name: cam_dzdx_3, per_wheel: true, type: Real, causality: input, unit: "1", start: 0.0,
     description: "Slope of cam 3's height along x (the envelope's change across the strip over its width)"}
  - {name: cam_z_4, per_wheel: true, type: Real, causality: input, unit: m, start: 0.0,
     description: "Height of cam 4 of 5: the mean over its strip (cam_base / 4 wide, centred at hub_x + (8/4 - 1) cam_half_base) of the lowest point of a disc of the unloaded radius resting on the road"}
  - {name: cam_dzdx_4, per_wheel: true, type: Real, causality: input, unit: "1", start: 0.0,
     description: "Slope of cam 4's height along x (the envelope's change across the strip over its width)"}
  - {name: cam_base, per_wheel: true, type: Real, causality: input, unit: m, start: 0.0,
     description: "Length of the row of cams the road computed these heights for (its cam_base output)"}
  - {name: road_cam_radius, type: Real, causality: input, unit: m, start: -1.0,
     description: "Radius of the disc the road envelopes with (its cam_radius output): must be this tire's unloaded_radius"}
  - {name: road_dzdy, per_wheel: true, type: Real, causality: input, unit: "1", start: 0.0,
     description: "Cross slope of the ground under the hub"}
  - {name: road_vz, per_wheel: true, type: Real, causality: input, unit: m/s, start: 0.0,
     description: "Rate in time of the ground height under a fixed point (a tilting test rig; 0 on a fixed road)"}
  - {name: tire_fx, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "Force of the ground on the hub, global X"}
  - {name: tire_fy, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "Force of the ground on the hub, global Y"}
  - {name: tire_fz, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "Force of the ground on the hub, global Z (never negative on level ground)"}
  - {name: tire_mx, per_wheel: true, type: Real, causality: output, unit: N.m, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "Moment of the ground's forces about the hub (they act at the contact point), global X"}
  - {name: tire_my, per_wheel: true, type: Real, causality: output, unit: N.m, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "Moment of the ground's forces about the hub, global Y"}
  - {name: tire_mz, per_wheel: true, type: Real, causality: output, unit: N.m, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "Moment of the ground's forces about the hub, global Z"}
  - {name: normal_force, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "Wheel load: the force along the ground normal (>= 0)"}
  - {name: lateral_force, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "Lateral force in the ground plane, positive to the wheel's left"}
  - {name: longitudinal_force, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "Rolling resistance in the ground plane, positive forward"}
  - {name: deflection, per_wheel: true, type: Real, causality: output, unit: m, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "Compression of the tire along the ground normal; negative when airborne"}
  - {name: lateral_deflection, per_wheel: true, type: Real, causality: output, unit: m,
     description: "Lateral deflection y of the contact point against the wheel (a state)"}
  - {name: contact, per_wheel: true, type: Boolean, causality: output, variability: discrete, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base, road_dzdy, road_vz],
     description: "True while the tire pushes on the ground"}
  - {name: contact_half_length, per_wheel: true, type: Real, causality: output, unit: m,
     description: "Half the contact length at the nominal load, a = r0 (q1 sqrt(rho / r0) + q2 rho / r0), rho = nominal_load / stiffness"}
  - {name: cam_half_base, per_wheel: true, type: Real, causality: output, unit: m,
     description: "Half the length of the row of cams asked of the road: tandem_ratio x contact_half_length"}
  - {name: effective_height, per_wheel: true, type: Real, causality: output, unit: m, depends: [cam_z_0, cam_z_1, cam_z_2, cam_z_3, cam_z_4],
     description: "Effective road height under the hub: the weighted mean of the cam heights"}
  - {name: effective_slope, per_wheel: true, type: Real, causality: output, unit: "1", depends: [cam_z_0, cam_dzdx_0, cam_z_1, cam_dzdx_1, cam_z_2, cam_dzdx_2, cam_z_3, cam_dzdx_3, cam_z_4, cam_dzdx_4, cam_base],
     description: "Effective road slope: the weighted least-squares slope of the cam heights along the row"}
  # ---- continuous states (Model Exchange; Co-Simulation integrates them exactly over a step)
  - {name: q_lateral, per_wheel: true, type: Real, causality: local, unit: m, state: true,
     description: "Lateral deflection y of the contact point against the wheel, the state (lateral_deflection reports it)"}
