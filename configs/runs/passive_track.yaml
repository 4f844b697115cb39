description: >-
  The XT28 with the passive suspension (per-axle spring and damper from configs/xt28.yaml) on the estimated Skogforsk obstacle track (fmu_src/road/resources/skogforsk_track_estimate.csv) at 1 m/s (3.6 km/h; vibration test tracks are driven at 1-2 m/s, docs/data-sources.md), 75 s so that the rear axle clears the last obstacle.
include: [../xt28.yaml, ../tires/envelope.yaml]
seed: 1
components:
  body: {parameters: {speed: 1.0}}
  road: {parameters: {mode: track}}
experiment: {start: 0.0, stop: 75.0, step: 0.001, master: gauss-seidel}
