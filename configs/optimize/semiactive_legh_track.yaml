# Semi-active L-EGH on the first 15 s of the estimated test track.
include: design_spaces/semiactive_legh.yaml
description: "Semi-active L-EGH: as semi-active EGH plus one levelling stiffness for all axles. Terrain: the first 15 s of the estimated test track (front axle over the obstacles from 5 to 15 m)."
base: ../runs/semiactive_legh_track.yaml
