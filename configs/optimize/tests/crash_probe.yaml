# Test fixture (tests/test_optimize.py): the design variable drives the crash_probe FMU
# (fmu_src/crash_probe) added to a 3 s XT28 run; probe.value = 1.0 makes the worker segfault in
# native code, 2.0 makes it hang. The test hands the executor those designs directly.
description: "Test fixture: a design variable that can crash (1.0) or hang (2.0) the worker"
base: ../../tests/xt28_crash_probe.yaml
variables:
- {name: probe_value, lower: 0.0, upper: 3.0, drives: [probe.value]}
- {name: k_front, lower: 100000.0, upper: 300000.0, drives: [susp.k_front]}
objectives: [a_v, tire_force_rms_sum]
algorithm: {name: nsga2, pop_size: 4, n_gen: 1, seed: 1}
evaluation: {timeout: 15.0}  # five times an evaluation, so a loaded machine does not time the good ones out
