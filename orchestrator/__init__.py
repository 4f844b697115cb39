"""Co-simulation and multi-objective optimization of forestry-machine suspensions.

Layers (each imports only those before it): config -> fmu -> system -> master -> metrics ->
optimize -> study/report/cli. `errors` and `paths` are shared leaves.
"""

__version__ = "0.1.0"
