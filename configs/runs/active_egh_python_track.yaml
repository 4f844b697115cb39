description: >-
  runs/active_egh_track.yaml with the controller written in Python (fmu_src/python/egh_active,
  pythonfmu) instead of the C susp_active: one line changed; see runs/active_egh_python_iso_f.yaml.
include: active_egh_track.yaml
components:
  susp: {fmu: ../../fmus/egh_active.fmu}
