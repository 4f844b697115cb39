description: >-
  Test fixture (tests/test_controllers.py): the quarter vehicle of quarter_car.yaml (quarter_body for
  wheel fl, tire_point, road from a profile CSV) with the active EGH controller (susp_active) instead of
  the passive suspension, plus the sensor connections the law reads (sprung vertical velocity at the
  unit, wheel acceleration). Pitch and roll stay at their start value 0. The test sets the gains.
components:
  body: {fmu: ../../fmus/quarter_body.fmu, parameters: {speed: 6.0, x0: 0.0, substeps: 4}}
  susp: {fmu: ../../fmus/susp_active.fmu}
  tire: {fmu: ../../fmus/tire_point.fmu}
  road: {fmu: ../../fmus/road.fmu, parameters: {mode: csv, profile_file: ../roads/flat.csv, dx: 0.01}}
connections:
  - {from: body.hub_x_fl,            to: road.hub_x_fl}
  - {from: body.hub_z_fl,            to: tire.hub_z_fl}
  - {from: body.hub_vz_fl,           to: tire.hub_vz_fl}
  - {from: body.hub_vx_fl,           to: tire.hub_vx_fl}
  - {from: road.road_z_fl,           to: tire.road_z_fl}
  - {from: road.road_dzdx_fl,        to: tire.road_dzdx_fl}
  - {from: tire.tire_fz_fl,          to: body.tire_fz_fl}
  - {from: body.arm_angle_fl,        to: susp.arm_angle_fl}
  - {from: body.arm_rate_fl,         to: susp.arm_rate_fl}
  - {from: body.act_force_static_fl, to: susp.act_force_static_fl}
  - {from: susp.act_force_fl,        to: body.act_force_fl}
  - {from: body.chassis_vz_fl,       to: susp.chassis_vz_fl}
  - {from: body.hub_az_fl,           to: susp.hub_az_fl}
  - {from: tire.deflection_fl,       to: susp.deflection_fl}
record:
  signals: [body.z_s, body.vz_s, body.az_s, body.z_u, body.hub_x_fl, body.hub_z_fl, body.arm_angle_fl,
            road.road_z_fl, tire.tire_fz_fl, tire.deflection_fl, susp.act_force_fl, susp.force_demand_fl,
            susp.deflection_est_fl]
  decimation: 1
experiment: {start: 0.0, stop: 10.0, step: 0.001, master: gauss-seidel}

# A one-corner fixture has no seat: no ISO 2631 metrics.
metrics: {enabled: false}
