# ../semiactive_egh_track.yaml on the linear body: the same variables, objectives, constraints and algorithm; the
# base run is ../../runs/semiactive_egh_track.yaml with the body swapped (../../runs/linear/semiactive_egh_track.yaml).
include: ../semiactive_egh_track.yaml
description: "The semi-active EGH suspension on the estimated obstacle track, as ../semiactive_egh_track.yaml, on the linear body xt28_body_linear."
base: ../../runs/linear/semiactive_egh_track.yaml
