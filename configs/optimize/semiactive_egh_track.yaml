# Semi-active EGH on the first 15 s of the estimated test track.
include: design_spaces/semiactive_egh.yaml
description: "Semi-active EGH: per-axle passive spring, stiffness cancellation k_c (negative, thesis convention), sky-hook and ground-hook damping (ranges after Appendix D). Terrain: the first 15 s of the estimated test track (front axle over the obstacles from 5 to 15 m)."
base: ../runs/semiactive_egh_track.yaml
