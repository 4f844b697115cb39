description: >-
  ../passive_track.yaml (the XT28 with the passive suspension on the estimated obstacle track) with the linear body
  xt28_body_linear (docs/body-linear.md) in place of xt28_body.
include: ../passive_track.yaml
components:
  body: {fmu: ../../../fmus/xt28_body_linear.fmu}
