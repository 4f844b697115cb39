description: >-
  ../active_legh_iso_f.yaml (the XT28 with the active L-EGH suspension on ISO 8608 class F terrain) with the linear body
  xt28_body_linear (docs/body-linear.md) in place of xt28_body.
include: ../active_legh_iso_f.yaml
components:
  body: {fmu: ../../../fmus/xt28_body_linear.fmu}
