# Active EGH on the first 15 s of the estimated test track.
include: design_spaces/active_egh.yaml
description: "Active EGH: per-axle sky-hook b_s, relative damping b_p, ground-hook b_g and the only spring k_c; the ranges are the 12 per-axle ranges of thesis Appendix D (its 13th variable, 0.7-1, is not identified in the text and is left out). Terrain: the first 15 s of the estimated test track (front axle over the obstacles from 5 to 15 m)."
base: ../runs/active_egh_track.yaml
