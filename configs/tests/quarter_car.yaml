description: >-
  Test fixture (tests/test_quarter_vehicle.py): one corner of the XT28 as a coupled quarter vehicle.
  The quarter_body FMU (sprung mass = per-wheel share of the chassis, unsprung = arm + wheel) carries
  the XT28 body's interface for wheel fl, so the real susp_passive and tire_point FMUs couple to it
  unchanged; their other five wheels stay unconnected at their start values. The road reads a profile
  CSV (here flat; the test overrides road.profile_file with its sine profiles). Connections as in
  configs/xt28.yaml, for fl only.
components:
  body: {fmu: ../../fmus/quarter_body.fmu, parameters: {speed: 6.0, x0: 0.0, substeps: 4}}
  susp: {fmu: ../../fmus/susp_passive.fmu}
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
record:
  signals: [body.z_s, body.vz_s, body.az_s, body.z_u, body.hub_x_fl, body.hub_z_fl, body.arm_angle_fl,
            road.road_z_fl, tire.tire_fz_fl, susp.act_force_fl]
  decimation: 1
experiment: {start: 0.0, stop: 10.0, step: 0.001, master: gauss-seidel}

# A one-corner fixture has no seat: no ISO 2631 metrics.
metrics: {enabled: false}
