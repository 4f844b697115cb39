# Semi-active L-EGH on ISO 8608 class F terrain.
include: design_spaces/semiactive_legh.yaml
description: "Semi-active L-EGH: as semi-active EGH plus one levelling stiffness for all axles. Terrain: 15 s (25 m) of ISO 8608 class F terrain at 6 km/h."
base: ../runs/semiactive_legh_iso_f.yaml
