"""The table the master benchmarks print: microseconds per step and the ratio of each row to the first."""

from __future__ import annotations


def print_per_step(rows: dict[str, float | str], width: int) -> None:
    """One line per row: its µs per step and its ratio to the first row (s per step); a text value
    (a master that is not available) is printed as it is."""
    reference = next(v for v in rows.values() if not isinstance(v, str))
    print(f"{'master':{width}s} {'us/step':>10s} {'ratio to (a)':>14s}")
    for name, value in rows.items():
        if isinstance(value, str):
            print(f"{name:{width}s} {value}")
        else:
            print(f"{name:{width}s} {1e6 * value:10.2f} {value / reference:13.1f}x")
