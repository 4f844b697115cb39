# Test fixture (tests/test_optimize.py): the optimizer on a machine that is not the XT28. The quarter
# vehicle of configs/tests/quarter_car.yaml (one corner: sprung and unsprung mass, the passive
# suspension's front spring and damper, a point tire) over 4 s of ISO 8608 class C at 3 m/s. It has
# no seat and no second side, so only the vertical axis is measured and there is no slope test.
description: "Test fixture: a quarter vehicle through cosim optimize (no XT28 topology, no slope test)"
base: ../../configs/tests/quarter_car.yaml
base_overrides:
- experiment.stop=4.0
- components.road.parameters.mode=iso8608
- components.road.parameters.iso_class=C
- components.body.parameters.speed=3.0
- metrics.enabled=true
- metrics.seat.z=body.az_s
- metrics.tire_forces=tire.tire_fz_fl
- metrics.tire_static=body.tire_fz_static_fl
variables:
- {name: k_front, lower: 50000.0, upper: 350000.0, drives: [susp.k_front]}
- {name: c_front, lower: 2000.0, upper: 60000.0, drives: [susp.c_front]}
objectives: [a_wz, tire_force_rms_sum]
slope: {enabled: false}
algorithm: {name: nsga2, pop_size: 6, n_gen: 2, seed: 3}
evaluation: {timeout: 60.0}
