"""The linear model file that `cosim linearize` writes and the `xt28_body_linear` FMU reads.

Plain text, whitespace-separated tokens, numbers as Python's `repr(float)` (C's `%.17g`), so every
number reads back to the same double; blank lines and lines starting with '#' are ignored
(docs/linear-model.md gives the layout). About a steady motion, with dx = x - x0 - x_rate t and
du = u - u0:  d(dx)/dt = A dx + B du,  y = y0 + y_rate t + C dx + D du.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from orchestrator.errors import InputError

MAGIC = "cosim-linear-model"
VERSION = "1"


@dataclass
class LinearModel:
    """A linearization of one FMU: names, the operating point and the four matrices (SI units, as the
    FMU's variables)."""

    model: str  # the non-linear FMU's model identifier
    states: list[str]
    inputs: list[str]
    outputs: list[str]
    parameters: list[tuple[str, float]]  # every parameter of the FMU and its value (Booleans 0/1)
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    y_rate: np.ndarray
    x_rate: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    comments: list[str] = field(default_factory=list)  # written as '# ' lines after the header

    def check_shapes(self) -> None:
        """ValueError unless every vector and matrix has the size its names give."""
        nx, nu, ny = len(self.states), len(self.inputs), len(self.outputs)
        expected = {"x0": (nx,), "u0": (nu,), "y0": (ny,), "y_rate": (ny,), "x_rate": (nx,),
                    "A": (nx, nx), "B": (nx, nu), "C": (ny, nx), "D": (ny, nu)}
        for name, shape in expected.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"{name} has shape {np.shape(getattr(self, name))}, expected {shape}")


def _number(value: float) -> str:
    return repr(float(value))


def _row(values: np.ndarray) -> str:
    return " ".join(_number(v) for v in values)


def format_linear_model(model: LinearModel) -> str:
    """The file's text."""
    model.check_shapes()
    lines = [f"{MAGIC} {VERSION}"]
    lines += [f"# {comment}" if comment else "#" for comment in model.comments]
    lines.append(f"model {model.model}")
    for section, names in (("states", model.states), ("inputs", model.inputs), ("outputs", model.outputs)):
        lines += [f"{section} {len(names)}", " ".join(names)]
    lines.append(f"parameters {len(model.parameters)}")
    lines += [f"{name} {_number(value)}" for name, value in model.parameters]
    for name in ("x0", "u0", "y0", "y_rate", "x_rate"):
        lines.append(f"{name} {_row(getattr(model, name))}".rstrip())
    for name in ("A", "B", "C", "D"):
        matrix = np.asarray(getattr(model, name), dtype=float)
        lines.append(f"{name} {matrix.shape[0]} {matrix.shape[1]}")
        lines += [_row(row) for row in matrix]
    lines.append("end")
    return "\n".join(lines) + "\n"


def write_linear_model(model: LinearModel, path: Path) -> None:
    """Write `model` to `path` (UTF-8, '\\n' line ends)."""
    with open(path, "w", encoding="utf-8", newline="\n") as stream:
        stream.write(format_linear_model(model))


class _Tokens:
    """The file's tokens in order, each with its line number, for messages."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.tokens: list[tuple[str, int]] = []
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            if line.strip() and not line.lstrip().startswith("#"):
                self.tokens += [(token, number) for token in line.split()]
        self.position = 0

    def _fail(self, expected: str) -> InputError:
        if self.position >= len(self.tokens):
            return InputError(f"{self.path}: ends early; expected {expected}")
        token, line = self.tokens[self.position]
        return InputError(f"{self.path}:{line}: {token!r}, expected {expected}")

    def next(self, expected: str) -> str:
        if self.position >= len(self.tokens):
            raise self._fail(expected)
        token = self.tokens[self.position][0]
        self.position += 1
        return token

    def keyword(self, word: str) -> None:
        if self.position >= len(self.tokens) or self.tokens[self.position][0] != word:
            raise self._fail(f"'{word}'")
        self.position += 1

    def count(self, what: str) -> int:
        token = self.next(f"the number of {what}")
        if not token.isdigit():
            self.position -= 1
            raise self._fail(f"the number of {what} (a non-negative integer)")
        return int(token)

    def numbers(self, n: int, what: str) -> np.ndarray:
        values = np.empty(n)
        for i in range(n):
            token = self.next(f"{n} numbers of {what}")
            try:
                values[i] = float(token)
            except ValueError:
                self.position -= 1
                raise self._fail(f"a number ({what}, entry {i + 1} of {n})") from None
        return values

    def matrix(self, name: str, rows: int, columns: int) -> np.ndarray:
        self.keyword(name)
        for size, expected in ((self.count(f"rows of {name}"), rows), (self.count(f"columns of {name}"), columns)):
            if size != expected:
                self.position -= 1
                raise self._fail(f"{name} of {rows} x {columns} (from the names)")
        return self.numbers(rows * columns, name).reshape(rows, columns)


def read_linear_model(path: str | Path) -> LinearModel:
    """Read a linear model file; InputError naming the file, the line and what was expected."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file (a linear model written by 'cosim linearize')")
    tokens = _Tokens(path)
    tokens.keyword(MAGIC)
    if tokens.next("the format version") != VERSION:
        tokens.position -= 1
        raise tokens._fail(f"format version {VERSION}")
    tokens.keyword("model")
    model = tokens.next("the model identifier")
    names = {}
    for section in ("states", "inputs", "outputs"):
        tokens.keyword(section)
        n = tokens.count(section)
        names[section] = [tokens.next(f"{n} names of {section}") for _ in range(n)]
    tokens.keyword("parameters")
    parameters = []
    for _ in range(tokens.count("parameters")):
        name = tokens.next("a parameter name")
        parameters.append((name, float(tokens.numbers(1, f"parameter {name}")[0])))
    nx, nu, ny = (len(names[s]) for s in ("states", "inputs", "outputs"))
    vectors = {}
    for name, n in (("x0", nx), ("u0", nu), ("y0", ny), ("y_rate", ny), ("x_rate", nx)):
        tokens.keyword(name)
        vectors[name] = tokens.numbers(n, name)
    A = tokens.matrix("A", nx, nx)
    B = tokens.matrix("B", nx, nu)
    C = tokens.matrix("C", ny, nx)
    D = tokens.matrix("D", ny, nu)
    tokens.keyword("end")
    if tokens.position != len(tokens.tokens):
        raise tokens._fail("nothing after 'end'")
    return LinearModel(model, names["states"], names["inputs"], names["outputs"], parameters, A=A, B=B, C=C,
                       D=D, **vectors)
