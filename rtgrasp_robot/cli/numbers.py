"""Numeric command-line options, checked when they are parsed: every number a verb takes is a
:class:`Whole` or a :class:`Real` with its range, so a wrong one is refused in one line
("argument --workers: must be a whole number, at least 1, got '0'") before any work starts."""

from __future__ import annotations

import argparse
import math

SEED_MAX = 2**32 - 1
"""The largest seed numpy's and torch's generators all take."""


def _number(value: float) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def _bounds(ge: float | None, gt: float | None, le: float | None) -> str:
    parts = [
        f"at least {_number(ge)}" if ge is not None else "",
        f"above {_number(gt)}" if gt is not None else "",
        f"at most {_number(le)}" if le is not None else "",
    ]
    return " and ".join(p for p in parts if p)


class Whole:
    """An argparse ``type``: a whole number within a range.

    Args:
        ge: The smallest accepted value.
        le: The largest accepted value.
    """

    def __init__(self, ge: int | None = None, le: int | None = None) -> None:
        self.ge = ge
        self.le = le
        self.__name__ = "whole number"

    def __call__(self, text: str) -> int:
        bounds = _bounds(self.ge, None, self.le)
        wanted = f"a whole number{', ' + bounds if bounds else ''}"
        try:
            value = int(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {wanted}, got {text[:40]!r}") from None
        if (self.ge is not None and value < self.ge) or (self.le is not None and value > self.le):
            raise argparse.ArgumentTypeError(f"must be {wanted}, got {text[:40]!r}")
        return value

    def __repr__(self) -> str:
        return f"Whole(ge={self.ge}, le={self.le})"


class Real:
    """An argparse ``type``: a finite number within a range (never NaN or infinite).

    Args:
        ge: Inclusive lower bound.
        gt: Exclusive lower bound.
        le: Inclusive upper bound.
    """

    def __init__(self, ge: float | None = None, gt: float | None = None, le: float | None = None) -> None:
        self.ge = ge
        self.gt = gt
        self.le = le
        self.__name__ = "number"

    def __call__(self, text: str) -> float:
        bounds = _bounds(self.ge, self.gt, self.le)
        wanted = f"a finite number{', ' + bounds if bounds else ''}"
        try:
            value = float(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {wanted}, got {text[:40]!r}") from None
        ok = (
            math.isfinite(value)
            and (self.ge is None or value >= self.ge)
            and (self.gt is None or value > self.gt)
            and (self.le is None or value <= self.le)
        )
        if not ok:
            raise argparse.ArgumentTypeError(f"must be {wanted}, got {text[:40]!r}")
        return value

    def __repr__(self) -> str:
        return f"Real(ge={self.ge}, gt={self.gt}, le={self.le})"


COUNT = Whole(ge=1)
"""How many of something: at least one."""
SEED = Whole(ge=0, le=SEED_MAX)
"""A random generator's seed."""
POSITIVE = Real(gt=0.0)
"""A finite number above zero (a learning rate, a number of epochs)."""
FRACTION = Real(ge=0.0, le=1.0)
"""A share, in [0, 1]."""
