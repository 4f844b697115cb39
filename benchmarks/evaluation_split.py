"""One optimizer evaluation timed in its parts, for the benchmarks that split it (optimize.py,
linear_body.py): the simulation, its loop, the metrics and the slope test."""

from __future__ import annotations

import time

import numpy as np


def middle_design(config) -> np.ndarray:  # noqa: ANN001 (OptimizeConfig)
    """The design at the middle of every variable's range."""
    return np.array([(v.lower + v.upper) / 2 for v in config.variables])


def timed_evaluation(evaluator, x: np.ndarray) -> dict[str, float]:  # noqa: ANN001 (CosimEvaluator)
    """Seconds of one evaluation of design `x` and of its parts."""
    from orchestrator.metrics.run_metrics import evaluate as run_metrics
    from orchestrator.optimize.evaluation import design_parameters

    parameters = design_parameters(evaluator.config, x)
    t0 = time.perf_counter()
    result = evaluator.simulator.run(parameters=parameters)
    t1 = time.perf_counter()
    run_metrics(result.frame(), evaluator.metrics_config)
    t2 = time.perf_counter()
    evaluator.slope_response(parameters)
    t3 = time.perf_counter()
    return {"total": t3 - t0, "simulation": t1 - t0, "loop": result.loop_seconds, "metrics": t2 - t1,
            "slope": t3 - t2}
