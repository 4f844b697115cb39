# A model written in Python, packaged with pythonfmu by `cosim build` (orchestrator/fmu/python_build.py).
name: egh_active                # = folder name = model identifier = FMU file name (fmus/egh_active.fmu)
description: >-
  Active suspension, EGH or L-EGH law, in Python (pythonfmu): the same model, variables and parameters
  as susp_active (fmu_src/susp_active/model.c), for swapping in with one line of a run config.
  Needs a Python host process (pythonfmu embeds the importer's CPython through libpython).
table: ../../susp_active        # the folder whose model.yaml declares the variables (the one list)
script: egh_active.py           # the pythonfmu slave (its module name must be unique in the process)
modules: [egh_active_law.py]    # further Python files shipped next to it in resources/
