description: >-
  runs/active_egh_iso_f.yaml with the controller written in Python (fmu_src/python/egh_active,
  packaged with pythonfmu): the same law, parameters and variables as the C susp_active, swapped in
  by one line. Gives the C run's time series (tests/test_python_controller.py). Needs the cosim
  process's Python (see docs/controllers.md, "The controller in Python").
include: active_egh_iso_f.yaml
components:
  susp: {fmu: ../../fmus/egh_active.fmu}
