"""Pure-function problems (no FMUs) that exercise the optimization pipeline against pymoo itself."""

from __future__ import annotations

import numpy as np
from pymoo.problems import get_problem


def zdt1(x: np.ndarray) -> np.ndarray:
    """ZDT1 (pymoo's implementation), f = [f1, f2] for one design vector in [0, 1]^n."""
    problem = get_problem("zdt1", n_var=len(x))
    return problem.evaluate(np.atleast_2d(x))[0]
