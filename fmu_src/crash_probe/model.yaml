name: crash_probe
description: >-
  Test fixture (tests/test_optimize.py): a do-nothing co-simulation FMU that misbehaves on purpose in
  native code. When its parameters are applied (model_setup) it raises SIGSEGV if value == crash_value
  and never returns (sleeps forever) if value == hang_value; otherwise its output follows value,
  and turns NaN from nan_after on (a run that diverges, tests/test_config_and_system.py); from
  crash_after on its fmi2DoStep raises SIGSEGV (tests/test_bad_input.py).
sources: [model.c]
variables:
  - {name: value, type: Real, causality: parameter, unit: "1", start: 0.0,
     description: "The value the optimizer sets (a design variable drives it)"}
  - {name: crash_value, type: Real, causality: parameter, unit: "1", start: 1.0,
     description: "value == crash_value: the FMU raises SIGSEGV in model_setup"}
  - {name: hang_value, type: Real, causality: parameter, unit: "1", start: 2.0,
     description: "value == hang_value: model_setup never returns (sleep(1) forever)"}
  - {name: nan_after, type: Real, causality: parameter, unit: s, start: -1.0,
     description: "From this time on (when >= 0) y is NaN: a simulation that diverges while stepping"}
  - {name: crash_after, type: Real, causality: parameter, unit: s, start: -1.0,
     description: "From this time on (when >= 0) fmi2DoStep raises SIGSEGV: a crash while stepping"}
  - {name: y, type: Real, causality: output, unit: "1",
     description: "Equals value (so the FMU has an output), NaN from nan_after on"}
