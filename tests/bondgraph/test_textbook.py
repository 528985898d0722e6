"""Textbook bond graphs against state equations derived by hand.

Every expected matrix and equation below is derived in the comments from the bond graph and the
conventions of DESIGN.md (R: e = R*f; C: e = q/C; I: f = p/I; TF: e1 = m*e2, f2 = m*f1;
GY: e1 = r*f2, e2 = r*f1; a bond into a junction counts +, out of it -). Nothing expected here
is computed by bondsim.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import bondsim as bs

S = sp.Symbol


def syms(names: str) -> list[sp.Symbol]:
    """Plain symbols (no assumptions), as bondsim promises to use."""
    return [sp.Symbol(n) for n in names.split()]


def assert_sym_equal(got, expected) -> None:
    """Symbolic matrix (or scalar) equality, entry by entry, via ``simplify(a - b) == 0``."""
    got = sp.Matrix(got) if isinstance(got, (list, tuple, sp.MatrixBase)) else sp.Matrix([got])
    if not isinstance(expected, (list, tuple, sp.MatrixBase)):
        expected = [expected]
    expected = sp.Matrix(expected)
    assert got.shape == expected.shape, f"shape {got.shape} != {expected.shape}: got {got}"
    for i in range(got.rows):
        for j in range(got.cols):
            diff = sp.simplify(got[i, j] - expected[i, j])
            assert diff == 0, (
                f"entry ({i}, {j}): got {got[i, j]}, expected {expected[i, j]} "
                f"(difference {diff})"
            )


def rhs(system) -> dict[sp.Symbol, sp.Expr]:
    """Map each state to its derivative."""
    return dict(zip(system.states, list(system.f)))


def reorder_columns(matrix, got_order, wanted_order) -> sp.Matrix:
    """Columns of ``matrix`` (ordered as ``got_order``) reordered to ``wanted_order``.

    The spec fixes the order of states (order of addition) but not of inputs; tests
    compare B and D column by input name.
    """
    matrix = sp.Matrix(matrix)
    assert set(got_order) == set(wanted_order), f"inputs {got_order} != {wanted_order}"
    cols = [matrix[:, list(got_order).index(u)] for u in wanted_order]
    return sp.Matrix.hstack(*cols) if cols else sp.zeros(matrix.rows, 0)


# ---------------------------------------------------------------------------------------------
# Mughal Ex. 5.6 / 5.8: mass-spring-damper
# ---------------------------------------------------------------------------------------------

MSD_TEXT = """
    # Mughal Ex. 5.6 / 5.8: mass-spring-damper
    Se:F -> 1:v
    1:v -> I:m
    1:v -> R:b
    1:v -> C:k      compliance = 1/k
"""

F, m, b, k = syms("F m b k")
p_m, q_k = syms("p_m q_k")

# Hand derivation (1-junction v, common flow v = p_m/m):
#   F - e_m - e_b - e_k = 0, e_b = b*p_m/m, e_k = q_k/C = k*q_k
#   dp_m/dt = e_m = F - b*p_m/m - k*q_k
#   dq_k/dt = f_k = v = p_m/m
MSD_F = sp.Matrix([F - b * p_m / m - k * q_k, p_m / m])
MSD_A = sp.Matrix([[-b / m, -k], [1 / m, 0]])
MSD_B = sp.Matrix([[1], [0]])
# Output spring force e(k) = q_k/C = k*q_k  ->  C = [[0, k]], D = [[0]]
MSD_C = sp.Matrix([[0, k]])
MSD_D = sp.Matrix([[0]])


@pytest.fixture
def msd():
    return bs.BondGraph.from_text(MSD_TEXT)


def test_mughal_5_6_mass_spring_damper_state_equations(msd):
    """Mughal Ex. 5.6: mass-spring-damper, states [p_m, q_k], input F."""
    sys = msd.state_equations()
    assert sys.states == [p_m, q_k]
    assert sys.inputs == [F]
    assert set(sys.params) == {m, b, k}
    assert_sym_equal(sys.f, MSD_F)


def test_mughal_5_8_mass_spring_damper_abcd_with_spring_force_output(msd):
    """Mughal Ex. 5.8: A, B; spring force output e(k) gives C = [[0, k]], D = [[0]]."""
    sys = msd.state_equations(outputs={"Fk": "e(k)"})
    assert sys.outputs == [S("Fk")]
    assert_sym_equal(sys.g, sp.Matrix([k * q_k]))
    lin = sys.linearize()
    assert_sym_equal(lin.A, MSD_A)
    assert_sym_equal(lin.B, MSD_B)
    assert_sym_equal(lin.C, MSD_C)
    assert_sym_equal(lin.D, MSD_D)


def test_mass_spring_damper_outputs_of_every_kind(msd):
    """Outputs e(X), f(X), q(X), p(X) and an expression, each on the element's own bond."""
    sys = msd.state_equations(
        outputs={
            "Fk": "e(k)",  # spring force k*q_k
            "v": "f(m)",  # velocity p_m/m
            "x": "q(k)",  # spring displacement q_k
            "mom": "p(m)",  # momentum p_m
            "Pin": "e(F)*f(F)",  # power delivered by the source along its half arrow: F*p_m/m
        }
    )
    assert sys.outputs == syms("Fk v x mom Pin")
    assert_sym_equal(sys.g, sp.Matrix([k * q_k, p_m / m, q_k, p_m, F * p_m / m]))


def test_mass_spring_damper_text_outputs_and_param_defaults():
    """`param k = 100` sets a default; `output Fk = e(k)` declares an output in the text."""
    bg = bs.BondGraph.from_text(
        MSD_TEXT
        + """
    param k = 100
    output Fk = e(k)
    """
    )
    sys = bg.state_equations()
    assert sys.params[k] == 100
    assert sys.params[m] is None and sys.params[b] is None
    assert S("Fk") in sys.outputs
    assert_sym_equal(sys.g[sys.outputs.index(S("Fk"))], k * q_k)


def test_mass_spring_damper_sensors_become_outputs():
    """Sensors add no bond: Df on the 1-junction gives p_m/m, Dq on the spring gives q_k."""
    bg = bs.BondGraph.from_text(
        MSD_TEXT
        + """
    1:v -> Df:speed
    C:k -> Dq:x
    """
    )
    report = bg.assign_causality()
    assert sorted(report.integral_causality) == ["k", "m"]
    sys = bg.state_equations()
    assert sys.states == [p_m, q_k]
    assert_sym_equal(sys.f, MSD_F)
    got = dict(zip(sys.outputs, list(sys.g)))
    assert set(got) == {S("speed"), S("x")}
    assert_sym_equal(sp.Matrix([got[S("speed")], got[S("x")]]), sp.Matrix([p_m / m, q_k]))


@pytest.mark.parametrize("by_object", [False, True], ids=["names", "element-objects"])
def test_python_api_builds_the_same_mass_spring_damper(by_object):
    """The Python API (add, connect) builds the same System as the bond-list text."""
    bg = bs.BondGraph()
    elements = {
        "F": bs.Se("F"),
        "v": bs.One("v"),
        "m": bs.I("m"),
        "b": bs.R("b"),
        "k": bs.C("k", compliance=1 / sp.Symbol("k")),
    }
    for el in elements.values():
        bg.add(el)

    def ref(name):
        return elements[name] if by_object else name

    for tail, head in [("F", "v"), ("v", "m"), ("v", "b"), ("v", "k")]:
        bg.connect(ref(tail), ref(head))
    api = bg.state_equations(outputs={"Fk": "e(k)"})
    text = bs.BondGraph.from_text(MSD_TEXT).state_equations(outputs={"Fk": "e(k)"})
    assert api.states == text.states == [p_m, q_k]
    assert api.inputs == text.inputs == [F]
    assert api.outputs == text.outputs
    assert set(api.params) == set(text.params) == {m, b, k}
    assert_sym_equal(api.f, text.f)
    assert_sym_equal(api.g, text.g)
    assert_sym_equal(api.f, MSD_F)


def test_from_file_reads_the_same_model(tmp_path):
    """BondGraph.from_file reads the bond-list syntax like from_text."""
    path = tmp_path / "msd.bg"
    path.write_text(MSD_TEXT)
    sys = bs.BondGraph.from_file(path).state_equations()
    assert sys.states == [p_m, q_k]
    assert_sym_equal(sys.f, MSD_F)
    sys2 = bs.BondGraph.from_file(str(path)).state_equations()
    assert_sym_equal(sys2.f, MSD_F)


# --- causality report and printing --------------------------------------------------------


def test_mass_spring_damper_causality_report(msd):
    """Causality of the MSD: both storages integral, strokes as drawn in Mughal Fig. 5.x.

    Bonds (1-based, creation order): 1 F->v, 2 v->m, 3 v->b, 4 v->k.
    Se imposes effort on v: stroke at v.  I in integral causality receives effort: stroke at m.
    m then sets the 1-junction's flow, so b and k receive flow and return effort: strokes at v.
    No choice was arbitrary (source and storage fix everything).
    """
    report = msd.assign_causality()
    assert sorted(report.integral_causality) == ["k", "m"]
    assert list(report.derivative_causality) == []
    assert list(report.algebraic_loops) == []
    assert report.stroke(1) == "v"
    assert report.stroke(2) == "m"
    assert report.stroke(3) == "v"
    assert report.stroke(4) == "v"
    assert report.stroke(("F", "v")) == "v"
    assert report.stroke(("v", "m")) == "m"
    assert report.stroke(("v", "b")) == "v"
    assert report.stroke(("v", "k")) == "v"
    assert not report.arbitrary


def test_report_system_and_equations_print_readably(msd, capsys):
    """print(report), print(sys) (`dp_m/dt = ...`) and bg.equations() are readable text."""
    report = msd.assign_causality()
    sys = msd.state_equations()
    eqs = msd.equations()
    print(report)
    print(sys)
    print(eqs)
    out = capsys.readouterr().out
    rep_text, sys_text, eq_text = str(report), str(sys), str(eqs)
    for text in (rep_text, sys_text, eq_text):
        assert text.strip()
        assert "object at 0x" not in text
    assert "m" in rep_text and "k" in rep_text
    assert "integral" in rep_text.lower()
    assert "dp_m/dt" in sys_text
    assert "dq_k/dt" in sys_text
    assert "dp_m/dt" in out
    for name in ("m", "b", "k"):
        assert name in eq_text


# --- numbers and python-control ----------------------------------------------------------


# m = 2, b = 0.5, k = 100:  A = [[-b/m, -k], [1/m, 0]] = [[-0.25, -100], [0.5, 0]]
NUM_PARAMS = {"m": 2, "b": 0.5, "k": 100}
NUM_A = np.array([[-0.25, -100.0], [0.5, 0.0]])
NUM_B = np.array([[1.0], [0.0]])
NUM_C = np.array([[0.0, 100.0]])
NUM_D = np.array([[0.0]])


@pytest.mark.parametrize(
    "params",
    [NUM_PARAMS, {S("m"): 2, S("b"): 0.5, S("k"): 100}, {"m": 2, S("b"): 0.5, "k": 100}],
    ids=["names", "symbols", "mixed"],
)
def test_mass_spring_damper_numeric_matrices_and_unpacking(msd, params):
    """lin.numeric(params) gives numpy A, B, C, D that unpack as a tuple."""
    lin = msd.state_equations(outputs={"Fk": "e(k)"}).linearize()
    num = lin.numeric(params)
    for arr in (num.A, num.B, num.C, num.D):
        assert isinstance(arr, np.ndarray)
    A, B, C, D = num
    np.testing.assert_allclose(A, NUM_A)
    np.testing.assert_allclose(B, NUM_B)
    np.testing.assert_allclose(C, NUM_C)
    np.testing.assert_allclose(D, NUM_D)
    np.testing.assert_allclose(num.A, NUM_A)


def test_numeric_uses_parameter_defaults():
    """A parameter with a `param` default needs no value in numeric()."""
    bg = bs.BondGraph.from_text(MSD_TEXT + "\n    param k = 100\n")
    num = bg.state_equations().linearize().numeric({"m": 2, "b": 0.5})
    np.testing.assert_allclose(num.A, NUM_A)


def test_numeric_rejects_unknown_parameter(msd):
    """Unknown keys in params= are an error (DESIGN.md), not silently ignored."""
    lin = msd.state_equations().linearize()
    with pytest.raises((bs.BondsimError, KeyError, ValueError, TypeError)) as exc:
        lin.numeric({**NUM_PARAMS, "zeta_unknown": 1.0})
    assert "zeta_unknown" in str(exc.value)


def test_mass_spring_damper_to_control_state_space(msd):
    """lin.to_control(params) is a control.StateSpace with the hand-derived A.

    Characteristic polynomial s^2 + (b/m) s + k/m = s^2 + 0.25 s + 50.
    """
    control = pytest.importorskip("control")
    lin = msd.state_equations(outputs={"Fk": "e(k)"}).linearize()
    ss = lin.to_control(NUM_PARAMS)
    assert isinstance(ss, control.StateSpace)
    np.testing.assert_allclose(ss.A, NUM_A)
    np.testing.assert_allclose(ss.B, NUM_B)
    np.testing.assert_allclose(ss.C, NUM_C)
    np.testing.assert_allclose(ss.D, NUM_D)
    expected_poles = np.sort_complex(np.roots([1.0, 0.25, 50.0]))
    np.testing.assert_allclose(np.sort_complex(ss.poles()), expected_poles)
    # DC gain from F to spring force: at rest F = k*q, so Fk/F = 1.
    np.testing.assert_allclose(np.real(ss.dcgain()), 1.0)


# --- names are plain symbols --------------------------------------------------------------


def test_parameters_are_plain_symbols(msd):
    """sympy.Symbol("k") in user code is the same symbol as the model's k."""
    sys = msd.state_equations()
    for name in ("m", "b", "k"):
        assert sp.Symbol(name) in sys.params
        assert sp.Symbol(name) in sys.f.free_symbols
    assert sp.Symbol("F") in sys.inputs
    assert sp.Symbol("p_m") in sys.states


def test_names_I_E_S_N_C_Q_are_plain_symbols():
    """Element names and parameters I, E, S, N, C, Q are plain symbols, not sympy built-ins.

    Se:E -> 1:a {I:I, R:S (resistance = Q)} -> 0:b {C:C, R:N}
    1:a common flow p_I/I; 0:b common effort q_C/C.
      dp_I/dt = E - Q*p_I/I - q_C/C
      dq_C/dt = p_I/I - (q_C/C)/N
    """
    bg = bs.BondGraph.from_text(
        """
        Se:E -> 1:a
        1:a -> I:I
        1:a -> R:S      resistance = Q
        1:a -> 0:b
        0:b -> C:C
        0:b -> R:N
        """
    )
    sys = bg.state_equations()
    E_, I_, C_, N_, Q_ = syms("E I C N Q")
    p_I, q_C = syms("p_I q_C")
    assert sys.states == [p_I, q_C]
    assert sys.inputs == [E_]
    assert set(sys.params) == {I_, C_, N_, Q_}
    assert not sys.f.has(sp.I)
    assert not sys.f.has(sp.E)
    assert sys.f.free_symbols == {E_, I_, C_, N_, Q_, p_I, q_C}
    assert_sym_equal(sys.f, sp.Matrix([E_ - Q_ * p_I / I_ - q_C / C_, p_I / I_ - q_C / (C_ * N_)]))


# ---------------------------------------------------------------------------------------------
# Mughal Ex. 5.6(a): Se -> 1{C} -> 0{R1} -> 1{R2, I}
# ---------------------------------------------------------------------------------------------


def test_mughal_5_6a_two_loop_circuit():
    """Mughal Ex. 5.6(a): Se -> 1{C} -> 0{R1} -> 1{R2, I}, states [q_C, p_I].

    1:a (common flow dq_C/dt):  Vs - q_C/C - e0 = 0          ->  e0 = Vs - q_C/C
    0:b (common effort e0):     dq_C/dt - e0/R1 - p_I/I = 0  ->  dq_C/dt = (Vs - q_C/C)/R1 + p_I/I
    1:c (common flow p_I/I):    e0 - R2*p_I/I - dp_I/dt = 0  ->  dp_I/dt = Vs - q_C/C - R2*p_I/I
    A = [[-1/(R1*C), 1/I], [-1/C, -R2/I]], B = [[1/R1], [1]]
    """
    bg = bs.BondGraph.from_text(
        """
        Se:Vs -> 1:a
        1:a -> C:C
        1:a -> 0:b
        0:b -> R:R1
        0:b -> 1:c
        1:c -> R:R2
        1:c -> I:I
        """
    )
    Vs, C_, I_, R1, R2 = syms("Vs C I R1 R2")
    q_C, p_I = syms("q_C p_I")
    report = bg.assign_causality()
    assert sorted(report.integral_causality) == ["C", "I"]
    assert list(report.derivative_causality) == []
    assert list(report.algebraic_loops) == []
    sys = bg.state_equations()
    assert sys.states == [q_C, p_I]
    assert sys.inputs == [Vs]
    assert_sym_equal(
        sys.f, sp.Matrix([(Vs - q_C / C_) / R1 + p_I / I_, Vs - q_C / C_ - R2 * p_I / I_])
    )
    lin = sys.linearize()
    assert_sym_equal(lin.A, sp.Matrix([[-1 / (R1 * C_), 1 / I_], [-1 / C_, -R2 / I_]]))
    assert_sym_equal(lin.B, sp.Matrix([[1 / R1], [1]]))


# ---------------------------------------------------------------------------------------------
# Mughal §6.2: derivative causality, Se -> 1{R} -> 0{C1, C2}
# ---------------------------------------------------------------------------------------------

DERIV_TEXT = """
    Se:Vs -> 1:a
    1:a -> R:R
    1:a -> 0:b
    0:b -> C:C1{c1}
    0:b -> C:C2{c2}
"""


def parallel_capacitors(keep: str, drop: str):
    """Hand derivation with C_keep in integral and C_drop in derivative causality.

    0:b common effort e = q_keep/C_keep; C_drop receives it: q_drop = C_drop*e
        -> dependent q_drop = (C_drop/C_keep)*q_keep
    0:b flows: f_R = dq_keep/dt + dq_drop/dt = (1 + C_drop/C_keep)*dq_keep/dt
    1:a: Vs - R*f_R - e = 0 -> f_R = (Vs - q_keep/C_keep)/R
        -> dq_keep/dt = C_keep/(C_keep + C_drop)*(Vs - q_keep/C_keep)/R
    (two parallel capacitors behave as one of C1 + C2)
    Outputs: f(drop) = dq_drop/dt = C_drop/(C_keep + C_drop)*(Vs - q_keep/C_keep)/R,
             e(drop) = q_keep/C_keep.
    """
    Vs, R = syms("Vs R")
    Ck, Cd = S(keep), S(drop)
    qk, qd = S("q_" + keep), S("q_" + drop)
    drive = (Vs - qk / Ck) / R
    return {
        "state": qk,
        "f": Ck / (Ck + Cd) * drive,
        "dependent": {qd: Cd / Ck * qk},
        "f_drop": Cd / (Ck + Cd) * drive,
        "e_drop": qk / Ck,
    }


def test_mughal_6_2_parallel_capacitors_derivative_causality():
    """Mughal §6.2: Se -> 1{R} -> 0{C1, C2}: one capacitor in derivative causality."""
    bg = bs.BondGraph.from_text(DERIV_TEXT.replace("{c1}", "").replace("{c2}", ""))
    report = bg.assign_causality()
    assert len(report.derivative_causality) == 1
    (drop,) = report.derivative_causality
    assert drop in ("C1", "C2")  # the issue allows either
    keep = "C1" if drop == "C2" else "C2"
    assert list(report.integral_causality) == [keep]
    exp = parallel_capacitors(keep, drop)
    sys = bg.state_equations()
    assert sys.states == [exp["state"]]
    assert_sym_equal(sys.f, sp.Matrix([exp["f"]]))
    assert set(sys.dependent) == set(exp["dependent"])
    for key, value in exp["dependent"].items():
        assert_sym_equal(sp.Matrix([sys.dependent[key]]), sp.Matrix([value]))


@pytest.mark.parametrize("drop", ["C1", "C2"])
def test_parallel_capacitors_with_fixed_derivative_causality(drop):
    """`causality = derivative` on either capacitor pins it; the other keeps the state.

    Strokes: the derivative-causality C receives effort (stroke at the C); the integral C
    imposes effort on the 0-junction (stroke at b).
    """
    keep = "C1" if drop == "C2" else "C2"
    text = DERIV_TEXT.replace("{c1}", "    causality = derivative" if drop == "C1" else "")
    text = text.replace("{c2}", "    causality = derivative" if drop == "C2" else "")
    bg = bs.BondGraph.from_text(text)
    report = bg.assign_causality()
    assert list(report.derivative_causality) == [drop]
    assert list(report.integral_causality) == [keep]
    assert report.stroke(("b", drop)) == drop
    assert report.stroke(("b", keep)) == "b"
    exp = parallel_capacitors(keep, drop)
    sys = bg.state_equations(outputs={"i_drop": f"f({drop})", "v_drop": f"e({drop})"})
    assert sys.states == [exp["state"]]
    assert_sym_equal(sys.f, sp.Matrix([exp["f"]]))
    assert set(sys.dependent) == set(exp["dependent"])
    for key, value in exp["dependent"].items():
        assert_sym_equal(sp.Matrix([sys.dependent[key]]), sp.Matrix([value]))
    assert_sym_equal(sys.g, sp.Matrix([exp["f_drop"], exp["e_drop"]]))


# ---------------------------------------------------------------------------------------------
# Mughal §6.1: algebraic loop, Se -> 1{R1} -> 0{R2, I:L}
# ---------------------------------------------------------------------------------------------


def test_mughal_6_1_algebraic_loop_between_two_resistors():
    """Mughal §6.1 style: Se -> 1{R1} -> 0{R2, I:L}: R1 and R2 form an algebraic loop.

    Causality: Se fixes the effort of 1:a; L (on the 0-junction) gives flow to b and no
    storage fixes a's flow or b's effort. The bond a-b is strong for both junctions or for
    neither; either way one resistor's output is the other's input: a loop {R1, R2}, and the
    choice is arbitrary.

    Hand solution (e = effort of 0:b, p = p_L):
        0:b: f_a = e/R2 + p/L;   1:a: Vs = R1*f_a + e
        -> e*(1 + R1/R2) = Vs - R1*p/L -> e = R2*(Vs - R1*p/L)/(R1 + R2)
        dp_L/dt = e = R2/(R1 + R2)*Vs - R1*R2/(L*(R1 + R2))*p_L
    (Thevenin: Vs*R2/(R1 + R2) behind R1 || R2.)
    Outputs: e(R2) = e;  f(R1) = (Vs - e)/R1 = (Vs + R2*p/L)/(R1 + R2).
    """
    bg = bs.BondGraph.from_text(
        """
        Se:Vs -> 1:a
        1:a -> R:R1
        1:a -> 0:b
        0:b -> R:R2
        0:b -> I:L
        """
    )
    Vs, R1, R2, L = syms("Vs R1 R2 L")
    p_L = S("p_L")
    report = bg.assign_causality()
    assert list(report.integral_causality) == ["L"]
    assert list(report.derivative_causality) == []
    loops = [set(loop) for loop in report.algebraic_loops]
    assert len(loops) == 1, f"expected one loop, got {report.algebraic_loops}"
    assert {"R1", "R2"} <= loops[0]
    assert "L" not in loops[0] and "Vs" not in loops[0]
    assert report.arbitrary
    sys = bg.state_equations(outputs={"vR2": "e(R2)", "iR1": "f(R1)"})
    assert sys.states == [p_L]
    e_b = R2 * (Vs - R1 * p_L / L) / (R1 + R2)
    assert_sym_equal(sys.f, sp.Matrix([e_b]))
    assert_sym_equal(sys.g, sp.Matrix([e_b, (Vs + R2 * p_L / L) / (R1 + R2)]))
    lin = sys.linearize()
    assert_sym_equal(lin.A, sp.Matrix([[-R1 * R2 / (L * (R1 + R2))]]))
    assert_sym_equal(lin.B, sp.Matrix([[R2 / (R1 + R2)]]))


# ---------------------------------------------------------------------------------------------
# DC motor: Se:V -> 1{R:Ra, I:La} -> GY:Km -> 1{I:J, R:b, Se:TL}
# ---------------------------------------------------------------------------------------------

V, TL, Ra, La, Km, J, bm = syms("V TL Ra La Km J b")
p_La, p_J = syms("p_La p_J")


@pytest.mark.parametrize(
    "load_bond, sign",
    [("Se:TL -> 1:w", +1), ("1:w -> Se:TL", -1)],
    ids=["load-points-in", "load-points-out"],
)
def test_dc_motor_two_states(load_bond, sign):
    """DC motor: armature Ra, La; GY torque constant Km; rotor J, friction b; load TL.

    GY port 1 = bond 1:i -> GY (f1 = i = p_La/La), port 2 = GY -> 1:w (f2 = w = p_J/J):
        e1 = Km*f2 = Km*w (back emf), e2 = Km*f1 = Km*i (motor torque).
    Load torque direction: with `Se:TL -> 1:w` the source's power points into the shaft
    junction, so TL enters the junction sum with +, a positive TL drives the shaft (a braking
    load is a negative TL). Drawn `1:w -> Se:TL` (power from the shaft into the load), it
    enters with -.
        1:i: V - Ra*i - dp_La/dt - Km*w = 0  ->  dp_La/dt = V - Ra*p_La/La - Km*p_J/J
        1:w: Km*i - dp_J/dt - b*w +- TL = 0  ->  dp_J/dt = Km*p_La/La - b*p_J/J +- TL
    A = [[-Ra/La, -Km/J], [Km/La, -b/J]],  B (columns V, TL) = [[1, 0], [0, +-1]]
    """
    bg = bs.BondGraph.from_text(
        f"""
        Se:V -> 1:i
        1:i -> R:Ra
        1:i -> I:La
        1:i -> GY:Km
        GY:Km -> 1:w
        1:w -> I:J
        1:w -> R:b
        {load_bond}
        """
    )
    report = bg.assign_causality()
    assert sorted(report.integral_causality) == ["J", "La"]
    assert list(report.derivative_causality) == []
    sys = bg.state_equations()
    assert sys.states == [p_La, p_J]
    assert set(sys.inputs) == {V, TL}
    assert_sym_equal(
        sys.f,
        sp.Matrix([V - Ra * p_La / La - Km * p_J / J, Km * p_La / La - bm * p_J / J + sign * TL]),
    )
    lin = sys.linearize()
    assert_sym_equal(lin.A, sp.Matrix([[-Ra / La, -Km / J], [Km / La, -bm / J]]))
    assert_sym_equal(
        reorder_columns(lin.B, sys.inputs, [V, TL]), sp.Matrix([[1, 0], [0, sign]])
    )


GEAR_TEXT = """
    Se:V -> 1:i
    1:i -> R:Ra
    1:i -> I:La
    1:i -> GY:Km
    GY:Km -> 1:w1
    1:w1 -> I:J1
    1:w1 -> R:b
    1:w1 -> TF:gear     modulus = n
    TF:gear -> 1:w2
    1:w2 -> I:J2
    Se:TL -> 1:w2
"""

J1, J2, n = syms("J1 J2 n")
p_J1, p_J2 = syms("p_J1 p_J2")


def geared_motor_expected(drop: str):
    """Hand derivation of the geared DC motor with `drop` (J1 or J2) in derivative causality.

    TF port 1 = 1:w1 -> TF (f1 = w1), port 2 = TF -> 1:w2:  f2 = w2 = n*w1, e1 = n*e2.
    J1 integral fixes w1, the TF fixes w2 = n*w1, so J2 is forced into derivative
    causality: p_J2 = J2*w2 = n*J2/J1*p_J1.
        1:w2: e2 - dp_J2/dt + TL = 0  ->  e2 = dp_J2/dt - TL
        1:w1: Km*i - dp_J1/dt - b*w1 - n*e2 = 0
          ->  (1 + n^2*J2/J1)*dp_J1/dt = Km*i - b*w1 + n*TL
    With Jeq = J1 + n^2*J2 (f2 = n*f1 reflects J2 to the motor side as n^2*J2, from the kinetic
    energy J2*w2^2/2 = n^2*J2*w1^2/2):
        dp_J1/dt = J1/Jeq*(Km*p_La/La - b*p_J1/J1 + n*TL)
        dp_La/dt = V - Ra*p_La/La - Km*p_J1/J1
    If instead J1 is eliminated (state p_J2, w1 = p_J2/(n*J2), p_J1 = J1/(n*J2)*p_J2):
        dp_J2/dt = n*J2*dw1/dt = n*J2/Jeq*(Km*p_La/La - b*p_J2/(n*J2) + n*TL)
        dp_La/dt = V - Ra*p_La/La - Km*p_J2/(n*J2)
    """
    Jeq = J1 + n**2 * J2
    i = p_La / La
    if drop == "J2":
        w1 = p_J1 / J1
        return {
            "states": [p_La, p_J1],
            "f": [V - Ra * i - Km * w1, J1 / Jeq * (Km * i - bm * w1 + n * TL)],
            "dependent": {p_J2: n * J2 / J1 * p_J1},
        }
    w1 = p_J2 / (n * J2)
    return {
        "states": [p_La, p_J2],
        "f": [V - Ra * i - Km * w1, n * J2 / Jeq * (Km * i - bm * w1 + n * TL)],
        "dependent": {p_J1: J1 / (n * J2) * p_J2},
    }


def test_dc_motor_with_gear_reflects_second_inertia():
    """DC motor + TF gear + rigidly coupled J2: one inertia in derivative causality.

    Reduced model equals a single inertia Jeq = J1 + n^2*J2 on the motor shaft (TF: f2 = n*f1).
    """
    bg = bs.BondGraph.from_text(GEAR_TEXT)
    report = bg.assign_causality()
    assert len(report.derivative_causality) == 1
    (drop,) = report.derivative_causality
    assert drop in ("J1", "J2")
    assert sorted(report.integral_causality) == sorted(["La", "J1" if drop == "J2" else "J2"])
    exp = geared_motor_expected(drop)
    sys = bg.state_equations()
    assert sys.states == exp["states"]
    assert_sym_equal(sys.f, sp.Matrix(exp["f"]))
    assert set(sys.dependent) == set(exp["dependent"])
    for key, value in exp["dependent"].items():
        assert_sym_equal(sp.Matrix([sys.dependent[key]]), sp.Matrix([value]))


def test_dc_motor_with_gear_matches_single_reflected_inertia_numerically():
    """Eigenvalues of the geared motor equal those of one motor with J = J1 + n^2*J2.

    Ra = 1, La = 0.5, Km = 0.1, b = 0.2, J1 = 0.01, J2 = 0.04, n = 0.5:
        Jeq = 0.01 + 0.25*0.04 = 0.02
    single-inertia A = [[-Ra/La, -Km/Jeq], [Km/La, -b/Jeq]] = [[-2, -5], [0.2, -10]]
    characteristic polynomial s^2 + 12 s + (20 + 1) = s^2 + 12 s + 21.
    Reduced model in (p_La, p_J1), hand form: [[-2, -Km/J1], [J1*Km/(La*Jeq), -b/Jeq]]
        = [[-2, -10], [0.1, -10]]; B (V, TL) = [[1, 0], [0, n*J1/Jeq]] = [[1, 0], [0, 0.25]].
    """
    params = {"Ra": 1, "La": 0.5, "Km": 0.1, "b": 0.2, "J1": 0.01, "J2": 0.04, "n": 0.5}
    sys = bs.BondGraph.from_text(GEAR_TEXT).state_equations()
    num = sys.linearize().numeric(params)
    expected_eigs = np.sort_complex(np.roots([1.0, 12.0, 21.0]))
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(num.A)), expected_eigs)
    if sys.states == [p_La, p_J1]:
        np.testing.assert_allclose(num.A, [[-2.0, -10.0], [0.1, -10.0]])
        B = np.asarray(num.B)[:, [sys.inputs.index(V), sys.inputs.index(TL)]]
        np.testing.assert_allclose(B, [[1.0, 0.0], [0.0, 0.25]])


def test_geared_motor_python_api_with_explicit_tf_ports():
    """The Python API with explicit TF ports ("gear", 1) / ("gear", 2) builds the same model."""
    bg = bs.BondGraph()
    for el in [
        bs.Se("V"),
        bs.One("i"),
        bs.R("Ra"),
        bs.I("La"),
        bs.GY("Km"),
        bs.One("w1"),
        bs.I("J1"),
        bs.R("b"),
        bs.TF("gear", modulus=sp.Symbol("n")),
        bs.One("w2"),
        bs.I("J2"),
        bs.Se("TL"),
    ]:
        bg.add(el)
    bg.connect("V", "i")
    bg.connect("i", "Ra")
    bg.connect("i", "La")
    bg.connect("i", ("Km", 1))
    bg.connect(("Km", 2), "w1")
    bg.connect("w1", "J1")
    bg.connect("w1", "b")
    bg.connect("w1", ("gear", 1))
    bg.connect(("gear", 2), "w2")
    bg.connect("w2", "J2")
    bg.connect("TL", "w2")
    report = bg.assign_causality()
    assert len(report.derivative_causality) == 1
    (drop,) = report.derivative_causality
    exp = geared_motor_expected(drop)
    sys = bg.state_equations()
    assert sys.states == exp["states"]
    assert_sym_equal(sys.f, sp.Matrix(exp["f"]))
    assert set(sys.dependent) == set(exp["dependent"])
    for key, value in exp["dependent"].items():
        assert_sym_equal(sp.Matrix([sys.dependent[key]]), sp.Matrix([value]))


# ---------------------------------------------------------------------------------------------
# Nonlinear: mass on a cubic spring with quadratic drag
# ---------------------------------------------------------------------------------------------

NONLINEAR_TEXT = """
    Se:F -> 1:v
    1:v -> I:m
    1:v -> R:drag      effort = cd*f*abs(f)
    1:v -> C:spring    effort = k*q + k3*q**3
"""

cd, k3 = syms("cd k3")
q_s = S("q_spring")


def test_nonlinear_cubic_spring_quadratic_drag_state_equations():
    """Mass on a cubic spring with quadratic drag.

    1-junction v = p_m/m:  F - e_m - cd*v*|v| - (k*q + k3*q^3) = 0
        dp_m/dt = F - cd*(p_m/m)*|p_m/m| - k*q_spring - k3*q_spring^3
        dq_spring/dt = p_m/m
    """
    sys = bs.BondGraph.from_text(NONLINEAR_TEXT).state_equations()
    assert sys.states == [p_m, q_s]
    assert sys.inputs == [F]
    assert set(sys.params) == {m, cd, k, k3}
    v = p_m / m
    assert_sym_equal(
        sys.f, sp.Matrix([F - cd * v * sp.Abs(v) - k * q_s - k3 * q_s**3, p_m / m])
    )


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"x0": {"p_m": 0, "q_spring": 0}, "u0": {"F": 0}}, {"x0": {p_m: 0, q_s: 0}, "u0": {F: 0}}],
    ids=["default-at-rest", "names", "symbols"],
)
def test_nonlinear_linearize_at_rest_equals_linear_model(kwargs):
    """Linearized at rest, d(cd*f*|f|)/df = 2*cd*|f| = 0 and d(k q + k3 q^3)/dq = k:

    A = [[0, -k], [1/m, 0]], B = [[1], [0]]  (the linear MSD with b = 0, spring stiffness k).
    """
    sys = bs.BondGraph.from_text(NONLINEAR_TEXT).state_equations()
    lin = sys.linearize(**kwargs)
    assert_sym_equal(lin.A, sp.Matrix([[0, -k], [1 / m, 0]]))
    assert_sym_equal(lin.B, sp.Matrix([[1], [0]]))


def test_nonlinear_linearize_at_moving_operating_point():
    """At p_m = 3, q_spring = 0.5 (m = 1.5, cd = 0.2, k = 4, k3 = 8):

    d/dp_m of -cd*(p/m)|p/m| = -2*cd*|p|/m^2 = -2*0.2*3/2.25 = -0.5333...
    d/dq of -(k q + k3 q^3) = -(k + 3*k3*q^2) = -(4 + 3*8*0.25) = -10
    A = [[-0.5333..., -10], [1/1.5, 0]]
    """
    sys = bs.BondGraph.from_text(NONLINEAR_TEXT).state_equations()
    lin = sys.linearize(x0={"p_m": 3.0, "q_spring": 0.5}, u0={"F": 0.0})
    num = lin.numeric({"m": 1.5, "cd": 0.2, "k": 4, "k3": 8})
    np.testing.assert_allclose(num.A, [[-2 * 0.2 * 3 / 1.5**2, -10.0], [1 / 1.5, 0.0]])
    np.testing.assert_allclose(num.B, [[1.0], [0.0]])


# ---------------------------------------------------------------------------------------------
# Modulated: MTF with a modulus that depends on a state
# ---------------------------------------------------------------------------------------------

MTF_TEXT = """
    Se:T -> 1:w
    1:w -> I:J
    1:w -> C:theta     stiffness = kt
    1:w -> MTF:arm     modulus = l*cos(q_theta)
    MTF:arm -> C:s     stiffness = ks
"""

T_, kt, ks, l_ = syms("T kt ks l")
q_theta, q_sp = syms("q_theta q_s")


def test_modulated_transformer_arm_depends_on_angle_state():
    """MTF:arm, modulus l*cos(q_theta): a crank of length l pushing a spring ks.

    C:theta (torsion spring kt) on the shaft 1-junction integrates w, so q_theta is the angle.
    J integral fixes w; MTF port 1 f1 = w, port 2 f2 = l*cos(q_theta)*w into C:s;
    C:s returns e2 = ks*q_s and the MTF gives e1 = l*cos(q_theta)*ks*q_s to the shaft.
        dp_J/dt     = T - kt*q_theta - l*cos(q_theta)*ks*q_s
        dq_theta/dt = p_J/J
        dq_s/dt     = l*cos(q_theta)*p_J/J
    Linearized at rest (all zero): A = [[0, -kt, -l*ks], [1/J, 0, 0], [l/J, 0, 0]].
    """
    bg = bs.BondGraph.from_text(MTF_TEXT)
    report = bg.assign_causality()
    assert sorted(report.integral_causality) == ["J", "s", "theta"]
    assert list(report.derivative_causality) == []
    sys = bg.state_equations()
    assert sys.states == [S("p_J"), q_theta, q_sp]
    assert sys.inputs == [T_]
    assert set(sys.params) == {S("J"), kt, ks, l_}
    Jp, pJ = S("J"), S("p_J")
    mod = l_ * sp.cos(q_theta)
    assert_sym_equal(
        sys.f, sp.Matrix([T_ - kt * q_theta - mod * ks * q_sp, pJ / Jp, mod * pJ / Jp])
    )
    lin = sys.linearize()
    assert_sym_equal(
        lin.A, sp.Matrix([[0, -kt, -l_ * ks], [1 / Jp, 0, 0], [l_ / Jp, 0, 0]])
    )
    assert_sym_equal(lin.B, sp.Matrix([[1], [0], [0]]))


def test_modulated_transformer_python_api_with_string_modulus():
    """The same modulated model through the Python API, modulus given as a string."""
    bg = bs.BondGraph()
    for el in [
        bs.Se("T"),
        bs.One("w"),
        bs.I("J"),
        bs.C("theta", compliance=1 / kt),
        bs.MTF("arm", modulus="l*cos(q_theta)"),
        bs.C("s", compliance=1 / ks),
    ]:
        bg.add(el)
    bonds = [("T", "w"), ("w", "J"), ("w", "theta"), ("w", ("arm", 1)), (("arm", 2), "s")]
    for tail, head in bonds:
        bg.connect(tail, head)
    sys = bg.state_equations()
    Jp, pJ = S("J"), S("p_J")
    mod = l_ * sp.cos(q_theta)
    assert sys.states == [pJ, q_theta, q_sp]
    assert_sym_equal(
        sys.f, sp.Matrix([T_ - kt * q_theta - mod * ks * q_sp, pJ / Jp, mod * pJ / Jp])
    )


# ---------------------------------------------------------------------------------------------
# Conventions: fixed causality, explicit ports in text, floats stay floats
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("which", ["R1", "R2"])
@pytest.mark.parametrize("choice", ["effort_in", "flow_in"])
def test_algebraic_loop_result_does_not_depend_on_fixed_resistor_causality(which, choice):
    """Fixing either resistor's causality in the §6.1 loop gives the same hand-derived model.

    dp_L/dt = R2*(Vs - R1*p_L/L)/(R1 + R2) whatever the (arbitrary) resistor causality.
    """
    lines = {
        "R1": "1:a -> R:R1",
        "R2": "0:b -> R:R2",
    }
    lines[which] += f"    causality = {choice}"
    bg = bs.BondGraph.from_text(
        f"""
        Se:Vs -> 1:a
        {lines["R1"]}
        1:a -> 0:b
        {lines["R2"]}
        0:b -> I:L
        """
    )
    report = bg.assign_causality()
    # effort_in: the R receives effort, the stroke is at the R end
    at_r = report.stroke(("a", "R1") if which == "R1" else ("b", "R2"))
    assert (at_r == which) == (choice == "effort_in")
    Vs, R1, R2, L = syms("Vs R1 R2 L")
    p_L = S("p_L")
    sys = bg.state_equations()
    assert_sym_equal(sys.f, sp.Matrix([R2 * (Vs - R1 * p_L / L) / (R1 + R2)]))


def test_geared_motor_text_with_explicit_ports():
    """`TF:gear.1` / `TF:gear.2` and `GY:Km.1` / `GY:Km.2` name the ports explicitly."""
    text = (
        GEAR_TEXT.replace("1:i -> GY:Km", "1:i -> GY:Km.1")
        .replace("GY:Km -> 1:w1", "GY:Km.2 -> 1:w1")
        .replace("1:w1 -> TF:gear ", "1:w1 -> TF:gear.1 ")
        .replace("TF:gear -> 1:w2", "TF:gear.2 -> 1:w2")
    )
    assert "TF:gear.2" in text and "TF:gear.1" in text and "GY:Km.1" in text
    bg = bs.BondGraph.from_text(text)
    (drop,) = bg.assign_causality().derivative_causality
    exp = geared_motor_expected(drop)
    sys = bg.state_equations()
    assert sys.states == exp["states"]
    assert_sym_equal(sys.f, sp.Matrix(exp["f"]))


def test_floats_stay_floats():
    """`resistance = 0.5`, `compliance = 0.01`: floats in the output, no nsimplify.

    dp_m/dt = F - 0.5*p_m/m - q_k/0.01 = F - 0.5*p_m/m - 100.0*q_k
    """
    bg = bs.BondGraph.from_text(
        """
        Se:F -> 1:v
        1:v -> I:m
        1:v -> R:b      resistance = 0.5
        1:v -> C:k      compliance = 0.01
        """
    )
    sys = bg.state_equations()
    dp = sys.f[0]
    assert not any(isinstance(a, sp.Rational) and not a.is_Integer for a in dp.atoms(sp.Number))
    assert any(isinstance(a, sp.Float) for a in dp.atoms(sp.Number))
    vals = {F: 1.0, p_m: 2.0, m: 4.0, q_k: 0.03}
    np.testing.assert_allclose(float(dp.xreplace(vals)), 1.0 - 0.5 * 2.0 / 4.0 - 100.0 * 0.03)


def test_parameter_defaults_in_other_parameters_nest():
    """R2 = R3/2 with R3 = 4*R1 and R1 = 10: the RC charges with tau = 20*C1; a default
    that refers to itself is named."""
    bg = bs.BondGraph.from_text("param R1 = 10\nparam R2 = R3/2\nparam R3 = 4*R1\n"
                                "param C1 = 1e-3\nSe:u -> 1:i\n1:i -> R:R2\n1:i -> C:C1")
    system = bg.state_equations()
    assert {p.name for p in system.params} == {"R1", "R2", "R3", "C1"}
    res = system.simulate(0.1, inputs={"u": 1.0}, rtol=1e-10, atol=1e-14)
    assert res["q_C1"][-1] == pytest.approx(1e-3 * (1 - np.exp(-0.1 / 0.02)), rel=1e-8)
    loop = bs.BondGraph.from_text("param R2 = R3/2\nparam R3 = 4*R2\nSe:u -> 1:i\n"
                                  "1:i -> R:R2\n1:i -> C:C1").state_equations()
    with pytest.raises(bs.ModelError, match="R2 = R3/2 is not a number"):
        loop.simulate(0.1, params={"C1": 1.0})
