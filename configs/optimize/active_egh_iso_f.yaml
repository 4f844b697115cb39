# Active EGH on ISO 8608 class F terrain.
include: design_spaces/active_egh.yaml
description: "Active EGH: per-axle sky-hook b_s, relative damping b_p, ground-hook b_g and the only spring k_c; the ranges are the 12 per-axle ranges of thesis Appendix D (its 13th variable, 0.7-1, is not identified in the text and is left out). Terrain: 15 s (25 m) of ISO 8608 class F terrain at 6 km/h."
base: ../runs/active_egh_iso_f.yaml
