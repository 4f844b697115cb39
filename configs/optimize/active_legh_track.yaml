# Generated layout; edit freely. The body integrates with the midpoint rule (integrator_order=2): 30 %
# faster, metrics within 1e-6..6e-5 of RK4 (README, benchmarks). Objectives: ISO 2631-1 a_v (m/s2) and the sum of RMS dynamic tire forces (N).
# No static constraint: the active machine levels itself (thesis 4.2.1).
description: 'Active L-EGH: as active EGH plus one levelling stiffness for all axles. Terrain: the first 15 s of
  the estimated test track (front axle over the obstacles from 5 to 15 m).'
base: ../runs/active_legh_track.yaml
base_overrides:
- experiment.stop=15.0
- components.body.parameters.integrator_order=2
variables:
- name: b_s_front
  lower: 50000.0
  upper: 140000.0
  drives:
  - susp.b_s_front
- name: b_s_middle
  lower: 50000.0
  upper: 140000.0
  drives:
  - susp.b_s_middle
- name: b_s_rear
  lower: 50000.0
  upper: 140000.0
  drives:
  - susp.b_s_rear
- name: b_p_front
  lower: 1000.0
  upper: 6000.0
  drives:
  - susp.b_p_front
- name: b_p_middle
  lower: 1000.0
  upper: 6000.0
  drives:
  - susp.b_p_middle
- name: b_p_rear
  lower: 2000.0
  upper: 8000.0
  drives:
  - susp.b_p_rear
- name: b_g_front
  lower: 60000.0
  upper: 120000.0
  drives:
  - susp.b_g_front
- name: b_g_middle
  lower: 60000.0
  upper: 120000.0
  drives:
  - susp.b_g_middle
- name: b_g_rear
  lower: 60000.0
  upper: 180000.0
  drives:
  - susp.b_g_rear
- name: k_c_front
  lower: 200000.0
  upper: 350000.0
  drives:
  - susp.k_c_front
- name: k_c_middle
  lower: 200000.0
  upper: 350000.0
  drives:
  - susp.k_c_middle
- name: k_c_rear
  lower: 200000.0
  upper: 350000.0
  drives:
  - susp.k_c_rear
- name: k_l
  lower: 0.0
  upper: 100000.0
  drives:
  - susp.k_l_front
  - susp.k_l_middle
  - susp.k_l_rear
objectives:
- a_v
- tire_force_rms_sum
algorithm:
  name: nsga2
  pop_size: 30
  n_gen: 100
  seed: 1
stopping:
  window: 10
  tolerance: 0.0001
evaluation:
  timeout: 120.0
