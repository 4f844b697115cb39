"""Multi-fidelity NSGA-II (screen on the linear body, refine on the non-linear one) against plain
non-linear NSGA-II, on the same problem and seeds: the hypervolume reached ON THE NON-LINEAR MODEL
against the evaluations and the wall time spent.

The problem is configs/optimize/passive_track.yaml (6 variables, a_v and the sum of RMS tire forces,
the slope constraint) on the first `--stop` seconds of the track. For each seed, alternating:

  plain   NSGA-II on the non-linear body, `--gen` generations of `--pop`;
  multi   NSGA-II on the linear body (the body swapped, `components.body.fmu`) for `--screen`
          generations, the slope constraint's bound `--screen-max` (the config's 0.32, or tighter by
          the linear model's bias: it underestimates the load transfer), then NSGA-II on the non-linear body for `--refine` generations, its initial
          population the `--pop` best linear designs by NSGA-II's own survival (rank and crowding,
          feasible first) among every linear evaluation, evaluated non-linearly.

Every hypervolume is of non-linear evaluations only (the refinement's archive; the screening's
objectives are never counted), with one reference point for every run of a seed (1.1 × the worst
feasible non-linear value of all its runs). Time is the wall time from each optimization's start
(its workers' start-up included; printed apart too); the multi-fidelity run's includes its whole
linear screening.

    PYTHONPATH=. python benchmarks/multifidelity.py [--seeds 1 2 3] [--pop 16] [--gen 14]
        [--screen 8] [--refine 8] [--stop 10] [--screen-max 0.32 0.30] [--workers 2] [--json]
"""

from __future__ import annotations

import argparse
import io
import json
import sqlite3
import tempfile
import time
from pathlib import Path

import orchestrator  # noqa: F401  (before numpy: one BLAS thread per process, as in `cosim optimize`)
import numpy as np
from pymoo.algorithms.moo.nsga2 import RankAndCrowding
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.indicators.hv import HV
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from orchestrator.optimize import driver
from orchestrator.paths import configs_dir, fmu_out_dir

CONFIG = configs_dir() / "optimize" / "passive_track.yaml"


def optimize(out: Path, seed: int, pop: int, gen: int, stop: float, workers: int, linear: bool = False,
             initial: np.ndarray | None = None, slope_max: float | None = None) -> dict:
    """One `cosim optimize` of the problem; `initial`: the designs of its first generation; `slope_max`:
    the slope constraint's bound, if not the config's."""
    body = [f"components.body.fmu={fmu_out_dir() / 'xt28_body_linear.fmu'}"] if linear else []
    base = ", ".join([f"experiment.stop={stop}", "components.body.parameters.integrator_order=2", *body])
    overrides = [f"base_overrides=[{base}]", f"algorithm.pop_size={pop}", f"algorithm.n_gen={gen}",
                 f"algorithm.seed={seed}", "stopping=null"]
    if slope_max is not None:
        overrides.append(f"constraints=[{{metric: slope_load_transfer, max: {slope_max}}}]")
    plain = driver.new_algorithm
    if initial is not None:
        def seeded(config, problem):  # noqa: ANN001, ANN202  (pymoo's NSGA2 takes its first population as X)
            algorithm = driver.NSGA2(pop_size=config.algorithm.pop_size, sampling=initial)
            algorithm.setup(problem, termination=("n_gen", config.algorithm.n_gen), seed=config.algorithm.seed,
                            verbose=False)
            return algorithm
        driver.new_algorithm = seeded
    started = time.time()
    try:
        driver.run_optimization(CONFIG, overrides, out, workers=workers, stream=io.StringIO())
    finally:
        driver.new_algorithm = plain
    wall = time.time() - started
    with sqlite3.connect(out / driver.ARCHIVE_FILE) as connection:
        rows = [{"generation": g, "x": json.loads(x), "objectives": json.loads(f) if f else None,
                 "constraints": json.loads(c) if c else None, "status": s, "finished": t - started}
                for g, x, f, c, s, t in connection.execute(
                    "SELECT generation, x, objectives, constraints, status, finished FROM evaluations ORDER BY id")]
        first = connection.execute("SELECT MIN(finished - wall_time) FROM evaluations").fetchone()[0] - started
    return {"rows": rows, "wall": wall, "startup": first}


def best_designs(rows: list[dict], n: int, seed: int) -> np.ndarray:
    """The n designs NSGA-II's survival keeps among `rows` (feasible first, then by rank and crowding)."""
    penalty = 1e12
    X = np.array([r["x"] for r in rows])
    F = np.array([r["objectives"] if r["objectives"] else [penalty, penalty] for r in rows])
    G = np.array([(r["constraints"] or [1.0]) + [1.0 if r["status"] == "failed" else 0.0] for r in rows])
    population = Population.new(X=X, F=F, G=G)
    problem = Problem(n_var=X.shape[1], n_obj=F.shape[1], n_ieq_constr=G.shape[1])
    return RankAndCrowding().do(problem, population, n_survive=n, random_state=np.random.default_rng(seed)).get("X")


def hypervolume_curve(rows: list[dict], reference: np.ndarray) -> list[tuple[int, int, float, float]]:
    """Per generation: evaluations so far, wall time at its last evaluation (s), hypervolume of the
    feasible non-dominated set so far."""
    curve = []
    for g in sorted({r["generation"] for r in rows}):
        done = [r for r in rows if r["generation"] <= g]
        ok = np.array([r["objectives"] for r in done if r["status"] == "ok"])
        hv = 0.0
        if len(ok):
            front = ok[NonDominatedSorting().do(ok, only_non_dominated_front=True)]
            hv = float(HV(ref_point=reference)(front))
        curve.append((g, len(done), max(r["finished"] for r in done if r["generation"] == g), hv))
    return curve


def time_to_reach(curve: list[tuple], target: float, offset: float = 0.0, evaluations_before: int = 0) -> tuple:
    """(wall time, evaluations) at the first generation whose hypervolume reaches `target`, or (None, None)."""
    for _, evaluations, seconds, hv in curve:
        if hv >= target * (1 - 1e-12):
            return offset + seconds, evaluations_before + evaluations
    return None, None


def one_seed(seed: int, args: argparse.Namespace, folder: Path) -> dict:
    plain = optimize(folder / f"plain-{seed}", seed, args.pop, args.gen, args.stop, args.workers)
    runs = {}
    for bound in args.screen_max:
        name = f"{seed}-{bound}"
        screen = optimize(folder / f"screen-{name}", seed, args.pop, args.screen, args.stop, args.workers,
                          linear=True, slope_max=bound)
        initial = best_designs(screen["rows"], args.pop, seed)
        refine = optimize(folder / f"refine-{name}", seed, args.pop, args.refine, args.stop, args.workers,
                          initial=initial)
        first = [r for r in refine["rows"] if r["generation"] == 1]
        runs[bound] = {"screen": screen, "refine": refine, "initial": initial,
                       "seeded": {tuple(x) for x in initial} <= {tuple(r["x"]) for r in first},
                       "seeds_feasible": sum(r["status"] == "ok" for r in first)}
    ok = np.array([r["objectives"] for r in plain["rows"] + [r for m in runs.values() for r in m["refine"]["rows"]]
                   if r["status"] == "ok"])
    reference = 1.1 * ok.max(axis=0)
    plain_curve = hypervolume_curve(plain["rows"], reference)
    target = plain_curve[-1][3]
    plain_t, plain_n = time_to_reach(plain_curve, target)
    result = {"seed": seed, "reference": reference.tolist(),
              "plain": {"wall": plain["wall"], "startup": plain["startup"], "evaluations": len(plain["rows"]),
                        "curve": plain_curve, "time_to_final_hv": plain_t, "evaluations_to_final_hv": plain_n},
              "multi": {}}
    for bound, m in runs.items():
        screen, refine = m["screen"], m["refine"]
        curve = hypervolume_curve(refine["rows"], reference)
        n_screen = len(screen["rows"])
        multi_t, multi_n = time_to_reach(curve, target, screen["wall"], n_screen)
        result["multi"][bound] = {
            "screen_wall": screen["wall"], "startup": screen["startup"] + refine["startup"],
            "screen_evaluations": n_screen, "screen_feasible": sum(r["status"] == "ok" for r in screen["rows"]),
            "seeded_first_generation": bool(m["seeded"]), "seeds_feasible_nonlinear": m["seeds_feasible"],
            "refine_wall": refine["wall"], "refine_evaluations": len(refine["rows"]), "curve": curve,
            "time_to_plain_final_hv": multi_t, "evaluations_to_plain_final_hv": multi_n}
    return result


def report(result: dict) -> None:
    plain = result["plain"]
    print(f"seed {result['seed']}: reference point {[round(v, 4) for v in result['reference']]}")
    print(f"  plain non-linear: {plain['evaluations']} evaluations in {plain['wall']:.1f} s "
          f"(start-up to the first evaluation {plain['startup']:.1f} s)")
    for bound, multi in result["multi"].items():
        print(f"  multi-fidelity, screening slope bound {bound}: {multi['screen_evaluations']} linear "
              f"({multi['screen_feasible']} feasible there) in {multi['screen_wall']:.1f} s, then "
              f"{multi['refine_evaluations']} non-linear in {multi['refine_wall']:.1f} s (start-ups "
              f"{multi['startup']:.1f} s); seeded: {multi['seeded_first_generation']}, "
              f"{multi['seeds_feasible_nonlinear']} of the seeds feasible on the non-linear model")
    header = f"    {'gen':>4s} {'plain evals':>11s} {'s':>7s} {'HV':>10s}"
    for bound in result["multi"]:
        header += f"   {'multi ' + str(bound) + ' evals':>17s} {'s':>7s} {'HV':>10s}"
    print(header)
    rows = max([len(plain["curve"])] + [len(m["curve"]) for m in result["multi"].values()])
    for k in range(rows):
        left = plain["curve"][k] if k < len(plain["curve"]) else None
        text = f"    {k + 1:4d} " + (f"{left[1]:11d} {left[2]:7.1f} {left[3]:10.2f}" if left else " " * 30)
        for multi in result["multi"].values():
            right = multi["curve"][k] if k < len(multi["curve"]) else None
            if right:
                text += (f"   {multi['screen_evaluations'] + right[1]:17d} {multi['screen_wall'] + right[2]:7.1f} "
                         f"{right[3]:10.2f}")
        print(text)
    print(f"  plain's final HV {plain['curve'][-1][3]:.2f}: plain {plain['time_to_final_hv']:.1f} s, "
          f"{plain['evaluations_to_final_hv']} evaluations")
    for bound, multi in result["multi"].items():
        t, n = multi["time_to_plain_final_hv"], multi["evaluations_to_plain_final_hv"]
        print(f"    multi-fidelity (screening bound {bound}): "
              + (f"{t:.1f} s, {n} evaluations" if t is not None else
                 f"not reached (final HV {multi['curve'][-1][3]:.2f})"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--pop", type=int, default=16)
    parser.add_argument("--gen", type=int, default=14, help="generations of the plain non-linear run")
    parser.add_argument("--screen", type=int, default=8, help="linear generations of the multi-fidelity run")
    parser.add_argument("--refine", type=int, default=8, help="non-linear generations of the multi-fidelity run")
    parser.add_argument("--stop", type=float, default=10.0, help="simulated seconds of the track per evaluation")
    parser.add_argument("--screen-max", type=float, nargs="+", default=[0.32, 0.30],
                        help="the slope constraint's bound in the linear screening (one multi-fidelity run each; "
                             "the config's is 0.32)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true", help="also print one machine-readable line")
    args = parser.parse_args()
    results = []
    with tempfile.TemporaryDirectory() as folder:
        for seed in args.seeds:
            results.append(one_seed(seed, args, Path(folder)))
            report(results[-1])
    if args.json:
        print(json.dumps({"arguments": vars(args), "results": results}))


if __name__ == "__main__":
    main()
