# ../semiactive_legh_iso_f.yaml on the linear body: the same variables, objectives, constraints and algorithm; the
# base run is ../../runs/semiactive_legh_iso_f.yaml with the body swapped (../../runs/linear/semiactive_legh_iso_f.yaml).
include: ../semiactive_legh_iso_f.yaml
description: "The semi-active L-EGH suspension on ISO 8608 class F terrain, as ../semiactive_legh_iso_f.yaml, on the linear body xt28_body_linear."
base: ../../runs/linear/semiactive_legh_iso_f.yaml
