"""Error types shared by every layer, and the exit codes the command line maps them to.

Exit code 2 means bad input (a file, key or value the user can fix); exit code 1 means a simulation
or build step failed on valid input.
"""

from __future__ import annotations

import difflib
import re
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import Any

# A message quotes at most this many characters of a value the user wrote (a 2 MB string is shown
# by its start and its length), and is at most MAX_MESSAGE_CHARACTERS long in all.
QUOTED_CHARACTERS = 80
MAX_MESSAGE_CHARACTERS = 2_000


def shown(value: Any) -> str:
    """`value` as a message quotes it: its repr, or, longer than QUOTED_CHARACTERS, the repr of its
    first QUOTED_CHARACTERS characters followed by its length."""
    if isinstance(value, str):
        if len(value) <= QUOTED_CHARACTERS:
            return repr(value)
        return f"{value[:QUOTED_CHARACTERS]!r}... ({len(value):,} characters)"
    text = repr(value)
    if len(text) <= QUOTED_CHARACTERS:
        return text
    return f"{text[:QUOTED_CHARACTERS]}... ({len(text):,} characters)"


# A run of this many characters without a space in a message is a value the message quotes whole
# (a path is shorter); `bounded` shortens it as `shown` would.
_LONG_WORD = re.compile(r"\S{400,}")


def bounded(message: str) -> str:
    """`message` with every quoted run of 400 or more characters without a space shortened to its
    first QUOTED_CHARACTERS characters and its length, then cut to MAX_MESSAGE_CHARACTERS, keeping its
    start (the file and key) and its end (what was expected): the net under every message that
    quotes a value without `shown`."""
    if len(message) <= MAX_MESSAGE_CHARACTERS:
        return message
    message = _LONG_WORD.sub(lambda m: f"{m.group()[:QUOTED_CHARACTERS]}... ({len(m.group()):,} characters)",
                             message)
    if len(message) <= MAX_MESSAGE_CHARACTERS:
        return message
    head, tail = MAX_MESSAGE_CHARACTERS // 2, MAX_MESSAGE_CHARACTERS // 4
    left_out = len(message) - head - tail
    return f"{message[:head]} [... {left_out:,} characters left out ...] {message[-tail:]}"


def printable(text: str) -> str:
    """`text` with the bytes of a name that is not UTF-8 (which Python carries as lone surrogates,
    '\\udcff') shown as escapes ('\\xff'), so any output stream can print it."""
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")


def not_utf8(text: str) -> bool:
    """Whether `text` holds bytes that are not UTF-8 (an argument or file name Python decoded with
    surrogate escapes)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return True
    return False


class CosimError(Exception):
    """Base of every error the command line reports as one clear message (bounded in length)."""

    exit_code = 1

    def __init__(self, *args: object) -> None:
        if len(args) == 1 and isinstance(args[0], str):
            args = (bounded(args[0]),)
        super().__init__(*args)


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
    """A ' (did you mean X?)' suffix naming the closest candidate, or '' when none is close (or
    `name` is too long to be a misspelling of one)."""
    if len(name) > 4 * QUOTED_CHARACTERS:
        return ""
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
    except ValueError as e:  # Python refuses to convert an integer of more digits than its limit
        if "integer string conversion" not in str(e):
            raise
        digits = getattr(sys, "get_int_max_str_digits", lambda: 4300)()
        raise InputError(f"{name}: an integer of more than {digits:,} digits; "
                         "expected a number a double can hold") from None
