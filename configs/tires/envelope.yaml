# The enveloping tire (fmus/tire_envelope.fmu): the tandem cam model of Schmeitz (2004) with a row of
# five cams, strips that tile the contact patch. The road gives each cam's height (the lowest point
# of a disc of the tire's unloaded radius resting on the road, averaged over the strip) around each
# hub; the tire tells the road where the row is (its centres over 0.8 x the contact length). For the test track and any road with obstacles (docs/tires.md).
# Include it after xt28.yaml.
components:
  tire: {fmu: ../../fmus/tire_envelope.fmu}
bindings:
  road: {envelope_radius: tire.unloaded_radius}
connections:
  - {from: road.cam_z_0_*,       to: tire.cam_z_0_*}
  - {from: road.cam_dzdx_0_*,    to: tire.cam_dzdx_0_*}
  - {from: road.cam_z_1_*,       to: tire.cam_z_1_*}
  - {from: road.cam_dzdx_1_*,    to: tire.cam_dzdx_1_*}
  - {from: road.cam_z_2_*,       to: tire.cam_z_2_*}
  - {from: road.cam_dzdx_2_*,    to: tire.cam_dzdx_2_*}
  - {from: road.cam_z_3_*,       to: tire.cam_z_3_*}
  - {from: road.cam_dzdx_3_*,    to: tire.cam_dzdx_3_*}
  - {from: road.cam_z_4_*,       to: tire.cam_z_4_*}
  - {from: road.cam_dzdx_4_*,    to: tire.cam_dzdx_4_*}
  - {from: road.cam_base_*,       to: tire.cam_base_*}
  - {from: road.cam_radius,       to: tire.road_cam_radius}
  - {from: tire.cam_half_base_*,  to: road.cam_half_base_*}
