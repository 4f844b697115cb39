"""Co-simulation and multi-objective optimization of forestry-machine suspensions.

Layers (each imports only those before it): config -> fmu -> system -> ssp -> master -> metrics ->
optimize -> study -> cli. `errors`, `paths`, `folders`, `provenance` and `stop_signals` are shared leaves.
"""

import os

__version__ = "0.1.0"

# One evaluation is one thread of native code; parallelism comes from worker processes, one per
# core. BLAS thread pools (numpy's and scipy's OpenBLAS) would only compete with them: idle, their
# threads spin, measured at 4 % of a worker's CPU samples. Set before numpy loads (this package is
# imported first by `cosim` and by every spawned worker); a value the user set is kept.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
