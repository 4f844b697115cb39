description: >-
  ../active_legh_track.yaml (the XT28 with the active L-EGH suspension on the estimated obstacle track) with the linear body
  xt28_body_linear (docs/body-linear.md) in place of xt28_body.
include: ../active_legh_track.yaml
components:
  body: {fmu: ../../../fmus/xt28_body_linear.fmu}
