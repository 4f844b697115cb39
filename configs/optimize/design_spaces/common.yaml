# What every XT28 suspension optimization shares. The body integrates with the midpoint rule
# (integrator_order=2): 30 % faster than RK4, metrics within 1e-6..6e-5 of it (docs/benchmarks.md).
# Objectives: ISO 2631-1 a_v (m/s2) and the sum of RMS dynamic tire forces (N).
base_overrides: [experiment.stop=15.0, components.body.parameters.integrator_order=2]
objectives: [a_v, tire_force_rms_sum]
algorithm: {name: nsga2, pop_size: 30, n_gen: 100, seed: 1}
stopping: {window: 10, tolerance: 0.0001}
evaluation: {timeout: 120.0}
