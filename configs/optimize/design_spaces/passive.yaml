# The design space of the passive suspension: a terrain file (../passive_track.yaml, ../passive_iso_f.yaml) includes it and names its base run.
include: common.yaml
variables:
- {name: k_front, lower: 50000.0, upper: 350000.0, drives: [susp.k_front]}
- {name: k_middle, lower: 50000.0, upper: 350000.0, drives: [susp.k_middle]}
- {name: k_rear, lower: 50000.0, upper: 350000.0, drives: [susp.k_rear]}
- {name: c_front, lower: 2000.0, upper: 60000.0, drives: [susp.c_front]}
- {name: c_middle, lower: 2000.0, upper: 60000.0, drives: [susp.c_middle]}
- {name: c_rear, lower: 2000.0, upper: 60000.0, drives: [susp.c_rear]}
# Static constraint (thesis 4.2.1): on a 10 deg lateral slope the transfer of the wheel loads
# (sum left - sum right)/total may not exceed 0.32 (estimate: the stiffest design of the box gives 0.26,
# about a rigid machine's 2 h tan(10 deg) / track, the softest 0.44).
constraints: [{metric: slope_load_transfer, max: 0.32}]
slope:
  angle_deg: 10.0
  ramp: 0.5
  settle: 5.0
  average: 0.1
  relaxation_rate: 3.0
  step: 0.004
