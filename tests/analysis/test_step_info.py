"""step_info: MATLAB's stepinfo definitions, python-control's, and textbook numbers."""

import math

import control
import numpy as np
import pytest

from bondsim import LinearSystem, ModelError
from bondsim.analysis import StepInfo, step_info, step_response


def mughal_8_2():
    # G(s) = (28 - 4s)/(s^2 + 2s + 17) in controllable canonical form
    return LinearSystem([[0.0, 1.0], [-17.0, -2.0]], [[0.0], [1.0]], [[28.0, -4.0]], [[0.0]])


def test_mughal_8_2_non_minimum_phase_step_at_one_second():
    t = np.linspace(0.0, 12.0, 24001)
    t, y = step_response(mughal_8_2(), t, t0=1.0)
    info = step_info(t, y, y_final=1.65, settling_threshold=0.1)
    assert info.rise_time == pytest.approx(0.2528, abs=0.002)
    assert info.overshoot == pytest.approx(51.61, abs=0.01)
    assert info.undershoot == pytest.approx(13.77, abs=0.01)
    assert info.peak == pytest.approx(2.5016, abs=1e-4)
    # the book's 1.9015 comes from a coarser MATLAB grid; the exact peak, where the impulse
    # response e^-τ (8 sin 4τ - 4 cos 4τ) vanishes for the second time, is at
    # τ = (atan(1/2) + π)/4 = 0.90130 after the step
    exact_peak = 1.0 + (math.atan(0.5) + math.pi) / 4
    assert info.peak_time == pytest.approx(exact_peak, abs=1e-3)
    assert info.peak_time == pytest.approx(1.9015, abs=1e-3)
    assert info["PeakTime"] - 1.0 == pytest.approx(0.9015, abs=1e-3)
    assert info["Overshoot"] == info.overshoot
    # settling: |y - 1.65| stays below 0.1 * max|y - 1.65| (the undershoot, 1.65 + 0.2271)
    bound = 0.1 * (1.65 + 0.1377 * 1.65)
    late = t > info.settling_time + 1e-3
    assert np.all(np.abs(y[late] - 1.65) <= bound + 1e-9)
    assert np.abs(y[t < info.settling_time - 1e-3] - 1.65).max() > bound
    # settling min/max after first reaching 90 % of 1.65
    first = np.argmax(y >= 0.9 * 1.65)
    assert info.settling_min == pytest.approx(y[first:].min())
    assert info.settling_max == pytest.approx(y[first:].max())


def test_first_order_lag_closed_forms():
    # y = K(1 - e^{-t/τ}): rise τ ln 9; settling within 2 % of the largest error K: τ ln 50
    tau, K = 0.5, 3.0
    t = np.linspace(0, 10, 20001)
    info = step_info(t, K * (1 - np.exp(-t / tau)), y_final=K)
    assert info.rise_time == pytest.approx(tau * math.log(9), abs=1e-6)
    assert info.settling_time == pytest.approx(tau * math.log(50), abs=1e-6)
    assert info.overshoot == 0 and info.undershoot == 0
    assert info.settling_min == pytest.approx(0.9 * K, abs=1e-3)
    assert info.peak == pytest.approx(K, rel=1e-6) and info.peak_time == t[-1]


def test_second_order_overshoot_closed_form():
    # ωn = 2, ζ = 0.3: overshoot 100 exp(-π ζ / sqrt(1 - ζ²)), peak time π / ωd
    wn, zeta = 2.0, 0.3
    lin = LinearSystem([[0.0, 1.0], [-wn**2, -2 * zeta * wn]], [[0.0], [wn**2]],
                       [[1.0, 0.0]], [[0.0]])
    t, y = step_response(lin, np.linspace(0, 20, 40001))
    info = step_info(t, y, y_final=1.0)
    assert info.overshoot == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)),
                                           abs=1e-4)
    assert info.peak_time == pytest.approx(math.pi / (wn * math.sqrt(1 - zeta**2)), abs=1e-3)


def test_python_control_definition_reproduces_control_step_info():
    lin = LinearSystem([[0.0, 1.0], [-4.0, -1.2]], [[0.0], [4.0]], [[1.0, 0.0]], [[0.0]])
    t, y = step_response(lin, np.linspace(0, 15, 3001))
    ours = step_info(t, y, y_final=1.0, definition="python-control")
    ref = control.step_info(y, t, yfinal=1.0)
    for key in ours.keys():
        assert ours[key] == pytest.approx(ref[key]), key
    # a stable step from rest without undershoot: the two definitions agree up to the grid
    # (MATLAB interpolates between samples, python-control takes samples)
    matlab = step_info(t, y, y_final=1.0)
    for key in ("RiseTime", "SettlingTime", "SettlingMin", "SettlingMax", "PeakTime"):
        assert matlab[key] == pytest.approx(ref[key], abs=2 * (t[1] - t[0])), key
    for key in ("Overshoot", "Undershoot", "Peak"):
        assert matlab[key] == pytest.approx(ref[key]), key


def test_definitions_differ_where_documented():
    # with an undershoot the largest error is not |y_final|: MATLAB's band is wider
    t, y = step_response(mughal_8_2(), np.linspace(0, 12, 12001))
    matlab = step_info(t, y, y_final=1.65, settling_threshold=0.1)
    pc = step_info(t, y, y_final=1.65, settling_threshold=0.1, definition="python-control")
    assert matlab.settling_time < pc.settling_time


def test_dict_style_access_and_mimo_layout():
    t = np.linspace(0, 5, 501)
    y = 1 - np.exp(-t)
    info = step_info(t, y)
    assert isinstance(info, StepInfo)
    assert dict(info.as_dict()) == {key: info[key] for key in info}
    assert len(info) == 8 and info["rise_time"] == info["RiseTime"]
    with pytest.raises(KeyError, match="no step characteristic"):
        info["Bandwidth"]
    with pytest.raises(AttributeError):
        info.peak = 2.0
    nested = step_info(t, np.stack([np.stack([y, 2 * y]), np.stack([y, y])]))
    assert len(nested) == 2 and len(nested[0]) == 2
    assert nested[0][1].peak == pytest.approx(2 * info.peak)


def test_unsettled_and_flat_responses():
    t = np.linspace(0, 5, 101)
    info = step_info(t, np.sin(3 * t), y_final=0.5)
    assert math.isnan(info.settling_time)
    flat = step_info(t, np.zeros_like(t))
    assert math.isnan(flat.rise_time) and flat.peak == 0


def test_error_paths():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ModelError, match="unknown step_info definition 'simulink'"):
        step_info(t, t, definition="simulink")
    with pytest.raises(ModelError, match="rise_time_limits"):
        step_info(t, t, rise_time_limits=(0.9, 0.1))
    with pytest.raises(ModelError, match="settling_threshold"):
        step_info(t, t, settling_threshold=2)
    with pytest.raises(ModelError, match="samples along time"):
        step_info(t, t[:-1])
    with pytest.raises(TypeError):
        step_info(t, t, SettlingTimeThreshold=0.1)


def test_wrong_types_are_type_errors():
    with pytest.raises(TypeError, match="arrays of numbers"):
        step_info(["a", "b"], [0.0, 1.0])
    with pytest.raises(ModelError, match="0 samples along time but t has 2"):
        step_info([0.0, 1.0], 1.0)
