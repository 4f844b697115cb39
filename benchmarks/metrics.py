"""Time to compute all metrics of one run: 60 s at 1 kHz, three seat axes and six tyre forces.

Prints the median over --repeat runs of the whole computation (seat_metrics + tire_load_rms_sum) and
the share of each part, each part timed on its own (medians too):

    weighting: up-sampling ×m       scipy.signal.resample_poly (m = 3 at 1 kHz), three axes
    weighting: IIR filter           scipy.signal.sosfilt at the internal rate, three axes
    rms, VDV, crest factor          three axes
    running rms / MTVV              three axes, τ = 1 s
    a_v, A(8), VDV(8h)              combining the axes
    tyre loads                      Σ RMS(F_i − F_i,static), six wheels

The target is under 50 ms for the whole. Absolute times drift on a shared machine.

    python benchmarks/metrics.py [--seconds 60] [--fs 1000] [--repeat 15]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
from scipy import signal as sps

from orchestrator.metrics import (
    a8,
    crest_factor,
    mtvv,
    rms,
    seat_metrics,
    tire_load_rms_sum,
    total_value,
    vdv,
    vdv_8h,
    weight,
)
from orchestrator.metrics.weighting import digital_filter


def run_times(call: Callable[[], object], repeat: int) -> list[float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return times


def median_seconds(call: Callable[[], object], repeat: int) -> float:
    return statistics.median(run_times(call, repeat))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--fs", type=float, default=1000.0)
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()

    rng = np.random.default_rng(2631)
    n = int(round(args.seconds * args.fs))
    low_pass = sps.butter(4, 30.0, fs=args.fs, output="sos")  # seat-like content below 30 Hz
    axes = [sps.sosfilt(low_pass, rng.standard_normal(n)) * gain for gain in (0.3, 0.3, 0.8)]
    static = np.array([42e3, 42e3, 31e3, 31e3, 31e3, 31e3])  # N
    forces = static[:, None] + 2e3 * sps.sosfilt(low_pass, rng.standard_normal((6, n)), axis=1)
    names = ("Wd", "Wd", "Wk")
    weighted = [weight(a, args.fs, w) for a, w in zip(axes, names)]
    plans = [digital_filter(args.fs, w) for w in names]
    fine = [sps.resample_poly(a - a[0], up, 1, padtype="edge") if up > 1 else a for a, (_, up) in zip(axes, plans)]

    def everything() -> None:
        seat_metrics(*axes, args.fs)
        tire_load_rms_sum(forces, static)

    aw_values = [rms(aw) for aw in weighted]
    vdv_values = [vdv(aw, args.fs) for aw in weighted]
    parts = {
        f"weighting: up-sampling x{plans[0][1]}": lambda: [
            sps.resample_poly(a - a[0], up, 1, padtype="edge") for a, (_, up) in zip(axes, plans) if up > 1
        ],
        "weighting: IIR filter": lambda: [sps.sosfilt(sos, x) for x, (sos, _) in zip(fine, plans)],
        "rms, VDV, crest factor": lambda: [(rms(aw), vdv(aw, args.fs), crest_factor(aw)) for aw in weighted],
        "running rms / MTVV": lambda: [mtvv(aw, args.fs) for aw in weighted],
        "a_v, A(8), VDV(8h)": lambda: (
            total_value(*aw_values), a8(aw_values, 28_800), vdv_8h(vdv_values, args.seconds)
        ),
        "tyre loads": lambda: tire_load_rms_sum(forces, static),
    }

    everything()  # warm the filter-design cache, as every run after the first finds it
    totals = run_times(everything, args.repeat)
    total = statistics.median(totals)
    timed = {name: median_seconds(call, args.repeat) for name, call in parts.items()}
    summed = sum(timed.values())
    print(f"all metrics, {args.seconds:g} s at {args.fs:g} Hz (3 seat axes, 6 tyre forces): "
          f"{total * 1e3:.1f} ms median of {args.repeat}, best {min(totals) * 1e3:.1f} ms (target < 50 ms)")
    for name, seconds in timed.items():
        print(f"  {name:<30} {seconds * 1e3:6.2f} ms  {100 * seconds / summed:5.1f} %")
    print(f"  {'(parts summed)':<30} {summed * 1e3:6.2f} ms")


if __name__ == "__main__":
    main()
