"""Step-response characteristics: rise time, settling, overshoot, undershoot, peak.

``definition="matlab"`` reproduces MATLAB's ``stepinfo`` on sampled data, with
``y_init = y[0]`` and ``y_final`` the last sample unless given. With the normalized response
``r = (y - y_init) / (y_final - y_init)``:

- RiseTime: from the first time r reaches the lower rise limit to the first time after that
  it reaches the upper one (default 10 % and 90 %), each interpolated linearly between
  samples;
- SettlingTime: the time after which ``|y - y_final|`` stays within ``settling_threshold``
  times its largest value ``max |y - y_final|`` (interpolated linearly at the last
  crossing);
- SettlingMin, SettlingMax: min and max of y from the first time the response reaches the
  upper rise limit;
- Overshoot, Undershoot: ``100 max(r) - 100`` and ``-100 min(r)`` in percent (zero when
  negative);
- Peak: ``max |y|``, and PeakTime the sample time at which it occurs.

Times are values of `t`, not durations from the step: for a step at ``t0`` subtract it.

``definition="python-control"`` reproduces python-control's ``step_info`` on data, which
differs: it assumes the response starts at 0 (limits and percentages relative to
``y_final`` alone), measures settling against ``settling_threshold * |y_final|`` and takes
times at samples (no interpolation), and clips SettlingMin/Max by ``y_final``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, fields

import numpy as np

from ..core.errors import ModelError

__all__ = ["StepInfo", "step_info", "DEFINITIONS"]

DEFINITIONS = ("matlab", "python-control")

_MATLAB_NAMES = {
    "RiseTime": "rise_time",
    "SettlingTime": "settling_time",
    "SettlingMin": "settling_min",
    "SettlingMax": "settling_max",
    "Overshoot": "overshoot",
    "Undershoot": "undershoot",
    "Peak": "peak",
    "PeakTime": "peak_time",
}


@dataclass(frozen=True)
class StepInfo:
    """Step-response characteristics; also readable by MATLAB field name
    (``info["RiseTime"]``), and as a mapping over those names.

    Attributes
    ----------
    rise_time, settling_time, settling_min, settling_max : float
    overshoot, undershoot : float
        In percent.
    peak, peak_time : float

    Examples
    --------
    A first-order lag ``1 - exp(-t)`` rises from 10 % to 90 % in ``ln 9 = 2.197`` s:

    >>> t = np.linspace(0, 10, 10001)
    >>> info = step_info(t, 1 - np.exp(-t))
    >>> round(info.rise_time, 3), round(info["RiseTime"], 3), info.overshoot
    (2.197, 2.197, 0.0)
    """

    rise_time: float
    settling_time: float
    settling_min: float
    settling_max: float
    overshoot: float
    undershoot: float
    peak: float
    peak_time: float

    def __getitem__(self, key: str) -> float:
        name = _MATLAB_NAMES.get(key, key)
        if name not in _MATLAB_NAMES.values():
            raise KeyError(f"no step characteristic {key!r}; known: {', '.join(_MATLAB_NAMES)}")
        return getattr(self, name)

    def keys(self) -> list[str]:
        """The MATLAB field names.

        Returns
        -------
        list of str

        Examples
        --------
        >>> t = np.linspace(0, 10, 101)
        >>> step_info(t, 1 - np.exp(-t)).keys()[:3]
        ['RiseTime', 'SettlingTime', 'SettlingMin']
        """
        return list(_MATLAB_NAMES)

    def __iter__(self) -> Iterator[str]:
        return iter(_MATLAB_NAMES)

    def __len__(self) -> int:
        return len(_MATLAB_NAMES)

    def as_dict(self) -> dict[str, float]:
        """``{MATLAB name: value}``.

        Returns
        -------
        dict of str to float

        Examples
        --------
        >>> t = np.linspace(0, 10, 10001)
        >>> round(step_info(t, 1 - np.exp(-t)).as_dict()["SettlingTime"], 2)
        3.91
        """
        return {key: getattr(self, name) for key, name in _MATLAB_NAMES.items()}


def _crossing(t: np.ndarray, r: np.ndarray, level: float, start: int = 0) -> tuple[float, int]:
    """First time from index `start` at which r reaches `level` (interpolated), its index."""
    hits = np.nonzero(r[start:] >= level)[0]
    if hits.size == 0:
        return math.nan, -1
    k = start + int(hits[0])
    if k == 0 or r[k - 1] >= level:
        return float(t[k]), k
    fraction = (level - r[k - 1]) / (r[k] - r[k - 1])
    return float(t[k - 1] + fraction * (t[k] - t[k - 1])), k


def _matlab(t, y, y_final, y_init, threshold, limits) -> StepInfo:
    peak_index = int(np.argmax(np.abs(y)))
    peak, peak_time = float(abs(y[peak_index])), float(t[peak_index])
    span = y_final - y_init
    if not np.isfinite(y_final) or span == 0:
        nan = math.nan
        return StepInfo(nan, nan, nan, nan, nan, nan, peak, peak_time)
    r = (y - y_init) / span
    low, k_low = _crossing(t, r, limits[0])
    high, k_high = _crossing(t, r, limits[1], max(k_low, 0)) if k_low >= 0 else (math.nan, -1)
    rise = high - low
    if k_high >= 0:
        settling_min, settling_max = float(y[k_high:].min()), float(y[k_high:].max())
    else:
        settling_min = settling_max = math.nan
    error = np.abs(y - y_final)
    bound = threshold * error.max()
    outside = np.nonzero(error > bound)[0]
    if outside.size == 0:
        settling = float(t[0])
    elif outside[-1] == t.size - 1:
        settling = math.nan
    else:
        k = int(outside[-1])
        fraction = (error[k] - bound) / (error[k] - error[k + 1])
        settling = float(t[k] + fraction * (t[k + 1] - t[k]))
    overshoot = max(0.0, 100.0 * (float(r.max()) - 1.0))
    undershoot = max(0.0, -100.0 * float(r.min()))
    return StepInfo(rise, settling, settling_min, settling_max, overshoot, undershoot,
                    peak, peak_time)


def _python_control(t, y, y_final, threshold, limits) -> StepInfo:
    # python-control's rules (control.step_info on time series), restated.
    nan = math.nan
    if not np.isfinite(y_final) or y_final == 0:
        return StepInfo(nan, nan, nan, nan, nan, nan, math.inf, math.inf)
    sign = np.sign(y_final)
    lower = np.nonzero(sign * (y - limits[0] * y_final) >= 0)[0]
    upper = np.nonzero(sign * (y - limits[1] * y_final) >= 0)[0]
    if lower.size == 0 or upper.size == 0:
        return StepInfo(nan, nan, nan, nan, nan, nan, math.inf, math.inf)
    rise = float(t[upper[0]] - t[lower[0]])
    outside = np.nonzero(np.abs(y / y_final - 1) >= threshold)[0]
    settled = 0 if outside.size == 0 else int(outside[-1]) + 1
    settling = float(t[settled]) if settled < t.size else nan
    settling_min = float(min(y[upper[0]:].min(), y_final))
    settling_max = float(max(y[upper[0]:].max(), y_final))
    excess = abs((sign * y).max()) - abs(y_final)
    overshoot = float(abs(100.0 * excess / y_final)) if excess > 0 else 0.0
    y_us = y[int((sign * y).argmin())]
    undershoot = float(-100.0 * y_us / y_final) if sign * y_us < 0 else 0.0
    peak_index = int(np.abs(y).argmax())
    return StepInfo(rise, settling, settling_min, settling_max, overshoot, undershoot,
                    float(abs(y[peak_index])), float(t[peak_index]))


def step_info(
    t: Sequence[float],
    y: Sequence[float],
    y_final: float | None = None,
    settling_threshold: float = 0.02,
    rise_time_limits: tuple[float, float] = (0.1, 0.9),
    definition: str = "matlab",
    y_initial: float | None = None,
):
    """Rise time, settling time and min/max, overshoot, undershoot, peak and peak time.

    Parameters
    ----------
    t : sequence of float
        Increasing sample times.
    y : array_like
        Samples of a step response: 1-D, or outputs x time, or outputs x inputs x time (the
        layout of `Response.y`).
    y_final : float, optional
        Steady-state value; default the last sample.
    settling_threshold : float, optional
        Fraction defining the settling band (see the module docstring).
    rise_time_limits : (float, float), optional
        Fractions of the way from the initial to the final value.
    definition : {"matlab", "python-control"}, optional
    y_initial : float, optional
        Value before the step (``"matlab"`` only); default the first sample.

    Returns
    -------
    StepInfo or list of StepInfo or list of list of StepInfo
        Following the shape of `y` without its time axis.

    Raises
    ------
    ModelError
        For an unknown definition, limits out of order, or mismatched lengths.

    Examples
    --------
    A first-order lag 1 - e^{-t} rises from 10 % to 90 % in ln 9 = 2.197 s:

    >>> t = np.linspace(0, 10, 10001)
    >>> info = step_info(t, 1 - np.exp(-t), y_final=1.0)
    >>> round(info.rise_time, 3), round(info["SettlingTime"], 3), info.overshoot
    (2.197, 3.912, 0.0)
    """
    if definition not in DEFINITIONS:
        raise ModelError(f"unknown step_info definition {definition!r}; "
                         f"use one of {', '.join(DEFINITIONS)}")
    lo, hi = rise_time_limits
    if not 0 <= lo < hi <= 1:
        raise ModelError(f"rise_time_limits must satisfy 0 <= low < high <= 1, got {lo}, {hi}")
    if not 0 < settling_threshold < 1:
        raise ModelError(f"settling_threshold must be between 0 and 1, got {settling_threshold}")
    try:
        t = np.asarray(t, dtype=float)
        y = np.asarray(y, dtype=float)
    except (TypeError, ValueError):
        raise TypeError("step_info needs t and y as arrays of numbers (y samples along the "
                        "last axis)") from None
    if t.ndim != 1 or y.ndim == 0 or y.shape[-1] != t.size:
        raise ModelError(f"y has {y.shape[-1] if y.ndim else 0} samples along time but t has "
                         f"{t.size}")
    if y.ndim > 1:
        return [step_info(t, row, y_final, settling_threshold, rise_time_limits, definition,
                          y_initial) for row in y]
    final = float(y[-1]) if y_final is None else float(y_final)
    if definition == "python-control":
        return _python_control(t, y, final, settling_threshold, (lo, hi))
    initial = float(y[0]) if y_initial is None else float(y_initial)
    return _matlab(t, y, final, initial, settling_threshold, (lo, hi))


# keep the field list and the MATLAB names in step
assert [f.name for f in fields(StepInfo)] == list(_MATLAB_NAMES.values())
_ = asdict
