# The XT28 system (xt28.yaml) wired for a controller suspension (susp_semiactive or susp_active):
# the passive wiring plus the sensor signals the EGH / L-EGH law reads : sprung vertical
# velocity at each unit, wheel acceleration, pitch and roll, and the tire deflection (read by the
# controller only when its parameter ideal_feedback is true; otherwise it is estimated).
# The run configs include this file and a tire (configs/tires/) and set components.susp.fmu. Included `connections` lists are
# extended, so only the sensor connections are written here.
include: xt28.yaml
bindings:
  # the controllers estimate the tire deflection by inverting the tire's own law
  susp: {tire_stiffness: tire.stiffness, tire_damping: tire.damping, gravity: body.gravity}
connections:
  - {from: body.chassis_vz_*,       to: susp.chassis_vz_*}
  - {from: body.hub_az_*,           to: susp.hub_az_*}
  - {from: body.pitch,              to: susp.pitch}
  - {from: body.roll,               to: susp.roll}
  - {from: tire.deflection_*,       to: susp.deflection_*}
record:
  signals: [body.seat_a*, body.x_cm, body.z_cm, body.roll, body.pitch, body.roll_rate, body.pitch_rate,
            body.arm_angle_*, body.arm_rate_*, body.tire_fz_static_*, tire.tire_fz_*, tire.deflection_*,
            road.road_z_*, susp.act_force_*, susp.force_demand_*, susp.deflection_est_*]
  decimation: 1
