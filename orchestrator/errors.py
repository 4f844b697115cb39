"""Error types shared by every layer, and the exit codes the command line maps them to.

Exit code 2 means bad input (a file, key or value the user can fix); exit code 1 means a simulation
or build step failed on valid input.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Iterator
from contextlib import contextmanager


class CosimError(Exception):
    """Base of every error the command line reports as one clear message."""

    exit_code = 1


class InputError(CosimError):
    """Bad user input: the message names the file, the key or variable, the value and what was expected."""

    exit_code = 2


class SimulationError(CosimError):
    """A simulation failed on valid input: an FMU error, a NaN, a signal out of its limits."""

    exit_code = 1


class BuildError(CosimError):
    """An FMU failed to build although its inputs were valid (compiler error, I/O)."""

    exit_code = 1


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """A ' (did you mean X?)' suffix naming the closest candidate, or '' when none is close."""
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


@contextmanager
def reading(name: str) -> Iterator[None]:
    """Turn what a parser or arithmetic raises on hostile input (nesting past Python's stack, a
    number past a float, memory exhausted) while reading the input `name` into an InputError naming
    it. Wrap readers of user input only: raised elsewhere, these are faults of cosim."""
    try:
        yield
    except RecursionError:
        raise InputError(f"{name}: nested too deeply to read") from None
    except OverflowError as e:
        raise InputError(f"{name}: a number too large to compute with ({e})") from None
    except MemoryError:
        raise InputError(f"{name}: too large to read into memory") from None
