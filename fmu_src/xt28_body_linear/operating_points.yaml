# The operating points whose linear models `cosim build` ships in this FMU's resources/: each is
# `cosim linearize` of the configuration below (the loaded XT28 with its passive suspension standing
# on a flat road; the body alone is linearized, so the suspension and tires do not enter) with the
# settings given. "vehicle:..." values are read from configs/xt28.yaml. At set-up the FMU picks the
# model linearized at the run's parameters: the body's defaults and the two speeds the shipped runs drive,
# and the optimizations' static slope test (standing, with the slope test's dynamic relaxation of
# configs/optimize/design_spaces/passive.yaml: relaxation_rate 3 1/s).
config: ../../configs/runs/static_flat.yaml
points:
  speed_iso: {components.body.parameters.speed: "vehicle:drive.speed_iso"}
  speed_track: {components.body.parameters.speed: "vehicle:drive.speed_track"}
  slope_test: {components.body.parameters.relaxation_rate: 3.0}
