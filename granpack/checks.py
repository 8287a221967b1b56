"""Input checks shared by every public function.

Each check names the parameter and its valid range in the message, so that a caller
(or the app's status line) can show it as it is. Booleans are refused as numbers:
``True`` is an ``int`` to Python but never a meaningful particle count or angle.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

import numpy as np


class ModelLimitError(ValueError):
    """The inputs are valid numbers but lie at or past a limit of the model itself.

    Raised, for instance, when a stacking angle plus the internal friction angle
    reaches 90 degrees (the two supports of a particle become parallel) or when the
    wall friction angle reaches it (a border particle would pull on its neighbour).
    """


def _interval(lo: float, hi: float, lo_open: bool, hi_open: bool) -> str:
    # An infinite end is never in the interval: [0, inf), not [0, inf].
    left = "(" if lo_open or lo == -math.inf else "["
    right = ")" if hi_open or hi == math.inf else "]"
    return f"{left}{lo:g}, {hi:g}{right}"


def check_real(
    name: str,
    value: object,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> float:
    """Return ``value`` as a float, or raise naming ``name`` and its range.

    Raises
    ------
    TypeError
        ``value`` is not a real number (a string, a bool, None, an array).
    ValueError
        ``value`` is nan, infinite, or outside the interval.
    """
    suffix = f" {unit}" if unit else ""
    rng = _interval(lo, hi, lo_open, hi_open)
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(
            f"{name} must be a real number in {rng}{suffix}; got {type(value).__name__} {value!r}"
        )
    try:
        x = float(value)
    except OverflowError:  # an integer past every float (10**400): past every bound too
        raise ValueError(f"{name} must lie in {rng}{suffix}; got an integer of "
                         f"{len(str(abs(int(value))))} digits") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number in {rng}{suffix}; got {x}")
    below = x <= lo if lo_open else x < lo
    above = x >= hi if hi_open else x > hi
    if below or above:
        raise ValueError(f"{name} must lie in {rng}{suffix}; got {shown(x, lo, hi)}")
    return x


def shown(x: float, *bounds: float) -> str:
    """``x`` as a message shows it: 6 significant digits, or all of them where fewer
    would read as one of ``bounds`` ("eps must be below 30; got 30" for 29.999999999)."""
    short = f"{x:g}"
    return repr(x) if any(short == f"{b:g}" and x != b for b in bounds) else short


def check_int(name: str, value: object, lo: int, hi: int) -> int:
    """Return ``value`` as an int in ``[lo, hi]``, or raise naming ``name`` and its range."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise TypeError(
            f"{name} must be a whole number in [{lo}, {hi}]; got {type(value).__name__} {value!r}"
        )
    n = int(value)
    if not lo <= n <= hi:
        raise ValueError(f"{name} must lie in [{lo}, {hi}]; got {n}")
    return n


def check_choice(name: str, value: object, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``, or raise naming them."""
    if not isinstance(value, str):
        raise TypeError(f"{name} must be one of {choices}; got {type(value).__name__} {value!r}")
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}; got {value!r}")
    return value


def check_array(
    name: str,
    value: object,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    lo_open: bool = False,
    unit: str = "",
) -> np.ndarray:
    """Return ``value`` as a float array with every entry finite and in ``[lo, hi]``."""
    if isinstance(value, str | bytes) or np.asarray(value).dtype.kind in "USOb":
        raise TypeError(f"{name} must be a real number or array of them; got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a real number or array of them; got {value!r}") from exc
    suffix = f" {unit}" if unit else ""
    rng = _interval(lo, hi, lo_open, False)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, in {rng}{suffix}; got a nan or inf")
    below = arr <= lo if lo_open else arr < lo
    if np.any(below) or np.any(arr > hi):
        got = (f"{arr.min():g}" if arr.min() == arr.max() else
               f"{arr.min():g} .. {arr.max():g}")
        raise ValueError(f"{name} must lie in {rng}{suffix}; got {got}")
    return arr


def check_dem_fills(fills: object, n: int, default: int, unit: str = "layer") -> np.ndarray:
    """The counts of grains (``unit``: "layer" rows or "sphere"s) at which a DEM measures:
    strictly increasing whole numbers in [1, n]; ``None`` gives ``default`` of them, evenly
    spaced up to n."""
    if fills is None:
        spread = np.round(np.linspace(n / default, n, default))
        return np.unique(spread.astype(int).clip(1, n))
    if isinstance(fills, str | bytes) or not isinstance(fills, Sequence | np.ndarray):
        raise TypeError(f"fills must be a sequence of {unit} counts in [1, {n}]; got {fills!r}")
    out = np.array([check_int(f"fills[{i}]", v, 1, n) for i, v in enumerate(fills)], dtype=int)
    if out.size == 0 or np.any(np.diff(out) <= 0):
        raise ValueError(f"fills must be strictly increasing {unit} counts in [1, {n}]; "
                         f"got {out.tolist()}")
    return out
