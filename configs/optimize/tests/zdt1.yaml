description: ZDT1 (no FMUs) through the optimization pipeline, compared with pymoo's own run in the tests.
function: orchestrator.optimize.test_problems:zdt1
variables:
  - {name: x1, lower: 0.0, upper: 1.0, drives: [f.x1]}
  - {name: x2, lower: 0.0, upper: 1.0, drives: [f.x2]}
  - {name: x3, lower: 0.0, upper: 1.0, drives: [f.x3]}
  - {name: x4, lower: 0.0, upper: 1.0, drives: [f.x4]}
  - {name: x5, lower: 0.0, upper: 1.0, drives: [f.x5]}
objectives: [f1, f2]
algorithm: {name: nsga2, pop_size: 20, n_gen: 15, seed: 1}
reference_point: [1.1, 11.0]
