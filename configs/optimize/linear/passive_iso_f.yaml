# ../passive_iso_f.yaml on the linear body: the same variables, objectives, constraints and algorithm; the
# base run is ../../runs/passive_iso_f.yaml with the body swapped (../../runs/linear/passive_iso_f.yaml).
include: ../passive_iso_f.yaml
description: "The passive suspension on ISO 8608 class F terrain, as ../passive_iso_f.yaml, on the linear body xt28_body_linear."
base: ../../runs/linear/passive_iso_f.yaml
