description: >-
  Test fixture (tests/test_optimize.py): the passive XT28 on ISO 8608 class F terrain, 3 s, plus the crash_probe
  FMU (fmu_src/crash_probe) as an unconnected extra component. An optimization whose design variable
  drives probe.value makes the worker segfault (probe.crash_value) or hang (probe.hang_value) in
  native code, to check that such a design costs only its own evaluation.
include: ../runs/passive_iso_f.yaml
components:
  probe: {fmu: ../../fmus/crash_probe.fmu, parameters: {crash_value: 1.0, hang_value: 2.0}}
experiment: {stop: 3.0}
