# ../active_egh_iso_f.yaml on the linear body: the same variables, objectives, constraints and algorithm; the
# base run is ../../runs/active_egh_iso_f.yaml with the body swapped (../../runs/linear/active_egh_iso_f.yaml).
include: ../active_egh_iso_f.yaml
description: "The active EGH suspension on ISO 8608 class F terrain, as ../active_egh_iso_f.yaml, on the linear body xt28_body_linear."
base: ../../runs/linear/active_egh_iso_f.yaml
