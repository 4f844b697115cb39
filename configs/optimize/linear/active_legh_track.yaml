# ../active_legh_track.yaml on the linear body: the same variables, objectives, constraints and algorithm; the
# base run is ../../runs/active_legh_track.yaml with the body swapped (../../runs/linear/active_legh_track.yaml).
include: ../active_legh_track.yaml
description: "The active L-EGH suspension on the estimated obstacle track, as ../active_legh_track.yaml, on the linear body xt28_body_linear."
base: ../../runs/linear/active_legh_track.yaml
