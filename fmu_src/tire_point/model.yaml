name: tire_point
description: >-
  Single-point tire for each of the six wheels: a spring and damper between the hub and the road
  point under it that only pushes (a wheel may leave the ground), and in the ground plane a lateral
  force with relaxation and a friction limit and rolling resistance (docs/tires.md). Valid where the
  road's wavelengths are long against the contact patch (ISO 8608 terrain); on obstacles use
  tire_envelope.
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
  - {name: road_z, per_wheel: true, type: Real, causality: input, unit: m, start: 0.0,
     description: "Road height under the hub"}
  - {name: road_dzdx, per_wheel: true, type: Real, causality: input, unit: "1", start: 0.0,
     description: "Road slope under the hub (times the forward speed: the road's vertical rate)"}
  - {name: road_dzdy, per_wheel: true, type: Real, causality: input, unit: "1", start: 0.0,
     description: "Cross slope of the ground under the hub"}
  - {name: road_vz, per_wheel: true, type: Real, causality: input, unit: m/s, start: 0.0,
     description: "Rate in time of the ground height under a fixed point (a tilting test rig; 0 on a fixed road)"}
  - {name: tire_fx, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "Force of the ground on the hub, global X"}
  - {name: tire_fy, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "Force of the ground on the hub, global Y"}
  - {name: tire_fz, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "Force of the ground on the hub, global Z (never negative on level ground)"}
  - {name: tire_mx, per_wheel: true, type: Real, causality: output, unit: N.m, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "Moment of the ground's forces about the hub (they act at the contact point), global X"}
  - {name: tire_my, per_wheel: true, type: Real, causality: output, unit: N.m, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "Moment of the ground's forces about the hub, global Y"}
  - {name: tire_mz, per_wheel: true, type: Real, causality: output, unit: N.m, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "Moment of the ground's forces about the hub, global Z"}
  - {name: normal_force, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "Wheel load: the force along the ground normal (>= 0)"}
  - {name: lateral_force, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "Lateral force in the ground plane, positive to the wheel's left"}
  - {name: longitudinal_force, per_wheel: true, type: Real, causality: output, unit: N, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "Rolling resistance in the ground plane, positive forward"}
  - {name: deflection, per_wheel: true, type: Real, causality: output, unit: m, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "Compression of the tire along the ground normal; negative when airborne"}
  - {name: lateral_deflection, per_wheel: true, type: Real, causality: output, unit: m,
     description: "Lateral deflection y of the contact point against the wheel (a state)"}
  - {name: contact, per_wheel: true, type: Boolean, causality: output, variability: discrete, depends: [hub_z, hub_vx, hub_vy, hub_vz, wheel_heading, wheel_roll_rate, road_z, road_dzdx, road_dzdy, road_vz],
     description: "True while the tire pushes on the ground"}
  # ---- continuous states (Model Exchange; Co-Simulation integrates them exactly over a step)
  - {name: q_lateral, per_wheel: true, type: Real, causality: local, unit: m, state: true,
     description: "Lateral deflection y of the contact point against the wheel, the state (lateral_deflection reports it)"}
