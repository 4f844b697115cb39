# Active L-EGH on ISO 8608 class F terrain.
include: design_spaces/active_legh.yaml
description: "Active L-EGH: as active EGH plus one levelling stiffness for all axles. Terrain: 15 s (25 m) of ISO 8608 class F terrain at 6 km/h."
base: ../runs/active_legh_iso_f.yaml
