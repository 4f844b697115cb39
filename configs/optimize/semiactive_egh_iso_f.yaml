# Semi-active EGH on ISO 8608 class F terrain.
include: design_spaces/semiactive_egh.yaml
description: "Semi-active EGH: per-axle passive spring, stiffness cancellation k_c (negative, thesis convention), sky-hook and ground-hook damping (ranges after Appendix D). Terrain: 15 s (25 m) of ISO 8608 class F terrain at 6 km/h."
base: ../runs/semiactive_egh_iso_f.yaml
