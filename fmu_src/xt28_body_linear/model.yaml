# XT28 vehicle body, linear: the state-space model d(dx)/dt = A dx + B du, y = y0 + y_rate t + C dx + D du
# of xt28_body about its operating point, read from a matrices file (the format `cosim linearize`
# writes, docs/body-linear.md), integrated exactly under the held inputs (zero-order hold).
# Its parameters, inputs and outputs are xt28_body's rows, taken from fmu_src/xt28_body/model.yaml
# (variables_from), so swapping the body in a run config is one line; below, the one parameter it
# adds and the descriptions that differ.
name: xt28_body_linear
description: >-
  XT28 forwarder body, linearized: xt28_body's interface (parameters, inputs and outputs), the linear
  state-space model of its operating point read from a matrices file and integrated exactly under
  inputs held over each step (zero-order hold); valid only at the parameter values it was linearized at.
model_exchange: false
sources: [linear_model.c, zoh.c, block.c, model.c]
variables_from:
  table: ../xt28_body
  causalities: [parameter, input, output]
variables:
  - {name: matrices, type: String, causality: parameter, variability: fixed, start: "",
     description: "The linear model file (cosim linearize CONFIG --out FILE); empty = resources/xt28_body_linear.txt of the FMU; relative paths from the working directory"}
  - {name: integrator_order, description: "Accepted for xt28_body's interface and ignored: the linear body integrates exactly (zero-order hold)"}
  - {name: substeps, description: "Accepted for xt28_body's interface and ignored: the linear body integrates exactly (zero-order hold)"}
  - {name: energy, description: "First-order (linear) approximation of xt28_body's energy about the operating point, as the matrices file gives it"}
  - {name: angmom_x, description: "First-order approximation of xt28_body's angmom_x about the operating point"}
  - {name: angmom_y, description: "First-order approximation of xt28_body's angmom_y about the operating point"}
  - {name: angmom_z, description: "First-order approximation of xt28_body's angmom_z about the operating point"}
