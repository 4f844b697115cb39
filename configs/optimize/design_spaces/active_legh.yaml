# The design space of the active L-EGH suspension: a terrain file (../active_legh_track.yaml, ../active_legh_iso_f.yaml) includes it and names its base run.
include: common.yaml
variables:
- {name: b_s_front, lower: 50000.0, upper: 140000.0, drives: [susp.b_s_front]}
- {name: b_s_middle, lower: 50000.0, upper: 140000.0, drives: [susp.b_s_middle]}
- {name: b_s_rear, lower: 50000.0, upper: 140000.0, drives: [susp.b_s_rear]}
- {name: b_p_front, lower: 1000.0, upper: 6000.0, drives: [susp.b_p_front]}
- {name: b_p_middle, lower: 1000.0, upper: 6000.0, drives: [susp.b_p_middle]}
- {name: b_p_rear, lower: 2000.0, upper: 8000.0, drives: [susp.b_p_rear]}
- {name: b_g_front, lower: 60000.0, upper: 120000.0, drives: [susp.b_g_front]}
- {name: b_g_middle, lower: 60000.0, upper: 120000.0, drives: [susp.b_g_middle]}
- {name: b_g_rear, lower: 60000.0, upper: 180000.0, drives: [susp.b_g_rear]}
- {name: k_c_front, lower: 200000.0, upper: 350000.0, drives: [susp.k_c_front]}
- {name: k_c_middle, lower: 200000.0, upper: 350000.0, drives: [susp.k_c_middle]}
- {name: k_c_rear, lower: 200000.0, upper: 350000.0, drives: [susp.k_c_rear]}
- {name: k_l, lower: 0.0, upper: 100000.0, drives: [susp.k_l_front, susp.k_l_middle, susp.k_l_rear]}
# No static constraint: the active machine levels itself (thesis 4.2.1).
