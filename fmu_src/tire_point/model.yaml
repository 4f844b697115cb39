name: tire_point
description: >-
  Single-point vertical tire for each of the six wheels: a linear spring and damper between the hub
  and the road point under it that only pushes (a wheel may leave the ground).
sources: [model.c]
variables:
  - {name: stiffness, type: Real, causality: parameter, unit: N/m, start: "xt28:tire.stiffness", min: 1.0,
     description: "Vertical stiffness (thesis Appendix B)"}
  - {name: damping, type: Real, causality: parameter, unit: N.s/m, start: "xt28:tire.damping", min: 0.0,
     description: "Vertical damping (thesis 4.1.4: 0.1 k in SI)"}
  - {name: unloaded_radius, type: Real, causality: parameter, unit: m, start: "xt28:tire.unloaded_radius", min: 0.01,
     description: "Radius of the unloaded, inflated tire (thesis Appendix B)"}
  - {name: hub_z, per_wheel: true, type: Real, causality: input, unit: m, start: 0.72486,
     description: "Hub centre height, global Z"}
  - {name: hub_vz, per_wheel: true, type: Real, causality: input, unit: m/s, start: 0.0,
     description: "Hub vertical velocity, global"}
  - {name: hub_vx, per_wheel: true, type: Real, causality: input, unit: m/s, start: 0.0,
     description: "Hub forward velocity, global (turns the road slope into a vertical road rate)"}
  - {name: road_z, per_wheel: true, type: Real, causality: input, unit: m, start: 0.0,
     description: "Road height under the hub"}
  - {name: road_dzdx, per_wheel: true, type: Real, causality: input, unit: "1", start: 0.0,
     description: "Road slope under the hub"}
  - {name: road_vz, per_wheel: true, type: Real, causality: input, unit: m/s, start: 0.0,
     description: "Rate in time of the road height under a fixed point (a tilting test rig; 0 on a fixed road)"}
  - {name: tire_fz, per_wheel: true, type: Real, causality: output, unit: N,
     depends: [hub_z, hub_vz, hub_vx, road_z, road_dzdx, road_vz],
     description: "Vertical force of the ground on the hub, global Z (never negative)"}
  - {name: deflection, per_wheel: true, type: Real, causality: output, unit: m,
     depends: [hub_z, road_z],
     description: "Compression of the tire: unloaded radius - (hub_z - road_z); negative when airborne"}
  - {name: contact, per_wheel: true, type: Boolean, causality: output, variability: discrete,
     depends: [hub_z, hub_vz, hub_vx, road_z, road_dzdx, road_vz],
     description: "True while the tire pushes on the ground"}
