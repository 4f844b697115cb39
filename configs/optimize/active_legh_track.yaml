# Active L-EGH on the first 15 s of the estimated test track.
include: design_spaces/active_legh.yaml
description: "Active L-EGH: as active EGH plus one levelling stiffness for all axles. Terrain: the first 15 s of the estimated test track (front axle over the obstacles from 5 to 15 m)."
base: ../runs/active_legh_track.yaml
