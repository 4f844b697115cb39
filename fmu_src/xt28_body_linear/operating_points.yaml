# The operating points whose linear models `cosim build` ships in this FMU's resources/: each is
# `cosim linearize` of the configuration below (the loaded XT28 with its passive suspension standing
# on a flat road; the body alone is linearized, so the suspension and tires do not enter) with the
# settings given. "vehicle:..." values are read from configs/xt28.yaml. At set-up the FMU picks the
# model linearized at the run's parameters: the body's defaults and the two speeds the shipped runs drive,
# and the optimizer's static slope test (docs/optimization.md), which stands (slope_test.standing of
# configs/xt28.yaml: speed 0) with the body's dynamic relaxation at the shipped optimization configs'
# slope.relaxation_rate (3 1/s).
config: ../../configs/runs/static_flat.yaml
points:
  speed_iso: {components.body.parameters.speed: "vehicle:drive.speed_iso"}
  speed_track: {components.body.parameters.speed: "vehicle:drive.speed_track"}
  slope_test: {components.body.parameters.speed: 0.0, components.body.parameters.relaxation_rate: 3.0}
