description: >-
  The unsuspended XT28 (arms locked: a fixed-axle machine with the arms' mass) on the estimated Skogforsk obstacle track (fmu_src/road/resources/skogforsk_track_estimate.csv) at 1 m/s (3.6 km/h; vibration test tracks are driven at 1-2 m/s, docs/data-sources.md), 75 s so that the rear axle clears the last obstacle.
include: [../xt28.yaml, ../tires/envelope.yaml]
seed: 1
components:
  body: {parameters: {speed: 1.0, arms_locked: true}}
  road: {parameters: {mode: track}}
experiment: {start: 0.0, stop: 75.0, step: 0.001, master: gauss-seidel}
