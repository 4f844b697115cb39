# Test fixture (tests/test_optimize.py): configs/optimize/passive_track.yaml made small enough for the
# test suite: 8 s of the test track (front axle over the first obstacles), a
# population of 6 for 3 generations. Everything else (variables, objectives, constraint) as there.
include: ../passive_track.yaml
description: "Test fixture: passive_track.yaml, small (8 s of track, pop 6, 3 generations)"
base_overrides:
- experiment.stop=8.0
algorithm: {name: nsga2, pop_size: 6, n_gen: 3, seed: 1}
evaluation: {timeout: 60.0}
