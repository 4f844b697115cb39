# ../passive_track.yaml on the linear body: the same variables, objectives, constraints and algorithm; the
# base run is ../../runs/passive_track.yaml with the body swapped (../../runs/linear/passive_track.yaml).
include: ../passive_track.yaml
description: "The passive suspension on the estimated obstacle track, as ../passive_track.yaml, on the linear body xt28_body_linear."
base: ../../runs/linear/passive_track.yaml
