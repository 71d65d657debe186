"""Plausibility warnings at the edge: an angle that looks given in the wrong unit.

Not errors (the value may be meant): a :class:`PlausibilityWarning` through :mod:`warnings`,
which the ``reorient`` command prints as one ``note:`` line on stderr. The rules:

* **a degree value that looks like radians** (a key ending in ``_deg``, :func:`degrees_look_like_radians`):
  a non-whole value of at most a turn (``0 < |v| <= 2 pi``) that, read as radians, is within
  :data:`ROUND_TOLERANCE_DEG` of a whole multiple of :data:`ROUND_STEP_DEG` (``1.0472`` is
  60.0 deg, ``0.5236`` 30.0 deg, ``1.5708`` 90.0 deg): people write round angles, so a
  round angle in radians is the likelier reading. For a rotation or a stop (the keys of
  :data:`SMALL_ANGLE_KEYS`) also any nonzero ``|v|`` below :data:`SMALL_DEG` (0.1 deg): no
  manoeuvre or stop is that small, a value in radians often is;
* **a radian value that looks like degrees** (an attitude or another angle option set in
  radians where degrees are usual, :func:`radians_look_like_degrees`): ``|v| > 2 pi``, more
  than a turn.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable

#: read as radians, a degree value this close (deg) to a round angle looks like radians
ROUND_TOLERANCE_DEG = 0.05
#: the round angles (deg): whole multiples of this
ROUND_STEP_DEG = 5.0
#: a rotation or stop smaller than this (deg, nonzero) looks like radians
SMALL_DEG = 0.1
#: the degree keys (by their last part) the small-value rule applies to
SMALL_ANGLE_KEYS = frozenset({"rotation_deg", "limits_deg", "yaw_limits_deg", "pitch_limits_deg"})


class PlausibilityWarning(UserWarning):
    """A value that is valid but probably not what was meant (module docstring)."""


def _round_in_radians(value: float) -> bool:
    deg = math.degrees(abs(value))
    nearest = ROUND_STEP_DEG * round(deg / ROUND_STEP_DEG)
    return nearest > 0.0 and abs(deg - nearest) <= ROUND_TOLERANCE_DEG


def degrees_look_like_radians(key: str, value: float) -> str | None:
    """Why ``value`` of the degree key ``key`` looks like radians, or None (module docstring)."""
    from reorient._validate import label, real  # numpy: not loaded with the CLI's warning class

    key, v = label("key", key), real("value", value)
    if v == 0.0 or not math.isfinite(v) or abs(v) > 2.0 * math.pi:
        return None
    name = key.rsplit(".", 1)[-1]
    if float(v).is_integer():
        return None
    if _round_in_radians(v):
        return (f"{key} = {v:g} is in degrees, but read as radians it is "
                f"{math.degrees(v):.4g} deg: was {math.degrees(v):.3g} meant?")
    if name in SMALL_ANGLE_KEYS and abs(v) < SMALL_DEG:
        return (f"{key} = {v:g} deg is smaller than {SMALL_DEG:g} deg: if it is in radians, "
                f"it is {math.degrees(v):.4g} deg")
    return None


def radians_look_like_degrees(key: str, value: float) -> str | None:
    """Why ``value`` (rad) of the angle ``key`` looks like degrees, or None (module docstring)."""
    from reorient._validate import label, real  # numpy: not loaded with the CLI's warning class

    key, v = label("key", key), real("value", value)
    if not math.isfinite(v) or abs(v) <= 2.0 * math.pi:
        return None
    return (f"{key} = {v:g} is in radians, more than a turn ({math.degrees(v):.4g} deg): if "
            f"{v:g} deg is meant, that is {math.radians(v):.4g} rad (a scenario file also takes "
            f"{key.rsplit('.', 1)[-1]}_deg)")


def check(key: str, values: float | Iterable[float], degrees: bool) -> None:
    """Warn (:class:`PlausibilityWarning`) for each of ``values`` of angle ``key`` that looks
    given in the wrong unit: in degrees when ``degrees``, else in radians. ``values`` are real
    numbers (a NaN or an infinity is not judged: its bound is the key's own check)."""
    from reorient._validate import flag, label, real_array

    label("key", key)
    rule = degrees_look_like_radians if flag("degrees", degrees) else radians_look_like_degrees
    items = real_array("values", values).ravel().tolist()
    for v in items:
        note = rule(key, v)
        if note is not None:
            warnings.warn(note, PlausibilityWarning, stacklevel=3)
            return


__all__ = ["PlausibilityWarning", "check", "degrees_look_like_radians", "radians_look_like_degrees"]
