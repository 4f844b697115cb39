"""The non-dominated set of an archive and its hypervolume (pymoo's implementations)."""

from __future__ import annotations

import numpy as np
from pymoo.indicators.hv import HV
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting


def feasible_front(records: list[dict]) -> list[dict]:
    """Non-dominated designs among the feasible (status ok) evaluations."""
    ok = [r for r in records if r["status"] == "ok"]
    if not ok:
        return []
    F = np.array([r["objectives"] for r in ok])
    front = NonDominatedSorting().do(F, only_non_dominated_front=True)
    return [ok[i] for i in sorted(front)]


def hypervolume(front: list[dict], reference: list[float]) -> float:
    if not front:
        return 0.0
    return float(HV(ref_point=np.array(reference))(np.array([r["objectives"] for r in front])))


def automatic_reference(records: list[dict]) -> list[float] | None:
    """1.1 x the worst feasible value of each objective in the first generation (fixed afterwards)."""
    ok = np.array([r["objectives"] for r in records if r["status"] == "ok"])
    if ok.size == 0:
        return None
    worst = ok.max(axis=0)
    return [float(w * 1.1 if w > 0 else w * 0.9 + 1e-12) for w in worst]
