"""Issue 7, planar mechanics from the component library, checked against closed forms and the
Lagrangian front end.

Conventions: a joint angle is positive counter-clockwise; a rod ``(rx, ry)`` is given in the
coordinates of its ``frame_a``; gravity is ``g`` along -y. Parameters are given as text
(``m="m1"``) so that the component model and the Lagrangian model share their names.
"""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import bondsim as bs
from bondsim.components import FRAME, ComponentModel, ConnectorType
from bondsim.components.library import rotational as rot
from bondsim.components.library import translational as tr
from bondsim.components.planar import (
    Body,
    Fixed,
    FixedTranslation,
    Prismatic,
    Revolute,
    Spring,
    SpringDamper,
    Torque,
    World,
    WorldForce,
)
from bondsim.core.errors import ModelError
from bondsim.lagrange import RigidBody2D
from bondsim.lagrange import gravity as weight

RNG = np.random.default_rng(11)


def gravity():
    return World("world", g="g", nx="0", ny="-1")


def ground():
    return Fixed("ground", x="0", y="0", phi="0")


def chain(model, *ports):
    """Connect consecutive (port, port) pairs."""
    for a, b in ports:
        model.connect(a, b)


def numbers(params):
    return {sp.Symbol(k): v for k, v in params.items()}


def assert_same_rates(ours, reference, rename, params, lows, highs, points=5):
    """Both Systems' state derivatives agree at random states and inputs; `rename` maps the
    reference's states to ours (``x_dot`` -> ``rail_v``)."""
    rates = dict(zip(ours.states, ours.f))
    theirs = {rename.get(s, s): e.xreplace(rename) for s, e in zip(reference.states, reference.f)}
    assert set(theirs) == set(rates)
    names = [*ours.states, *ours.inputs]
    for _ in range(points):
        point = dict(zip(names, RNG.uniform(lows, highs))) | numbers(params)
        for s in ours.states:
            a, b = float(rates[s].xreplace(point)), float(theirs[s].xreplace(point))
            assert abs(a - b) <= 1e-9 * (1 + abs(b)), (s, a, b)


# --- connectors -------------------------------------------------------------------------------

def test_a_frame_carries_three_pairs_and_single_pair_connectors_are_unchanged():
    assert FRAME.pairs == (("x", "fx"), ("y", "fy"), ("phi", "tau"))
    frame = Body("b").frame_a
    assert (frame.x, frame.fy, frame.tau) == sp.symbols("frame_a_x frame_a_fy frame_a_tau")
    assert frame.across == sp.symbols("frame_a_x frame_a_y frame_a_phi")
    flange = tr.Mass("m").flange_a
    assert (flange.across, flange.through) == (flange.s, flange.f) == sp.symbols(
        "flange_a_s flange_a_f")
    assert repr(tr.Mass("m").flange_a.kind) == (
        "ConnectorType(name='translational', across='s', through='f')")
    with pytest.raises(AttributeError, match="x, y, phi \\(across\\) and fx, fy, tau"):
        _ = frame.z


def test_connecting_three_frames_equates_each_across_and_balances_each_through():
    m = ComponentModel("tee")
    a, b, c = m.add(Fixed("a"), Body("b"), Body("c"))
    m.connect(a.frame, b.frame_a)
    m.connect(b.frame_a, c.frame_a)
    eqs = [str(e) for e in m.equation_set().equations if e.origin.startswith("connect")]
    for v in ("x", "y", "phi"):
        assert sum(f"_frame_a_{v} = a_frame_{v}" in e for e in eqs) == 2
    for f in ("fx", "fy", "tau"):
        assert f"a_frame_{f} + b_frame_a_{f} + c_frame_a_{f} = 0" in eqs


# --- a simple pendulum ------------------------------------------------------------------------

def pendulum(use_flange=False, **values):
    m = ComponentModel("pendulum")
    w, g, hinge, rod, bob = m.add(gravity(), ground(), Revolute("hinge", use_flange=use_flange),
                                  FixedTranslation("rod", rx="0", ry="-l"), Body("bob", **values))
    chain(m, (g.frame, hinge.frame_a), (hinge.frame_b, rod.frame_a), (rod.frame_b, bob.frame_a))
    return m


def test_simple_pendulum_has_order_two_and_the_closed_form_acceleration():
    system = pendulum(m="m", I="I").system()
    phi, w = sp.symbols("hinge_phi hinge_w")
    assert system.states == [phi, w] and not system.is_dae
    m, g, l, inertia = sp.symbols("m g l I")
    closed = -m * g * l / (inertia + m * l**2) * sp.sin(phi)
    for _ in range(5):
        point = dict(zip((phi, w, m, g, l, inertia), RNG.uniform([-3, -3, 0.5, 9, 0.2, 0],
                                                                  [3, 3, 2, 10, 1, 0.5])))
        assert float(system.f[0].xreplace(point)) == pytest.approx(point[w])
        assert float(system.f[1].xreplace(point)) == pytest.approx(
            float(closed.xreplace(point)), rel=1e-12, abs=1e-12)


def test_small_swings_of_a_pendulum_with_numeric_defaults_have_the_textbook_period():
    """T = 2 pi sqrt((I + m l^2)/(m g l)), the rod and world given as plain numbers."""
    m_ = ComponentModel("pendulum")
    w, g, hinge, rod, bob = m_.add(World("world"), Fixed("ground"), Revolute("hinge"),
                                   FixedTranslation("rod", rx=0.0, ry=-0.5),
                                   Body("bob", m=2.0, I=0.05))
    chain(m_, (g.frame, hinge.frame_a), (hinge.frame_b, rod.frame_a),
          (rod.frame_b, bob.frame_a))
    res = m_.system().simulate(np.linspace(0, 6, 6001), x0={"hinge_phi": 1e-3}, rtol=1e-10,
                               atol=1e-13)
    phi = res["hinge_phi"]
    up = np.flatnonzero((phi[:-1] < 0) & (phi[1:] >= 0))
    crossings = res.t[up] - phi[up] * (res.t[up + 1] - res.t[up]) / (phi[up + 1] - phi[up])
    period = np.mean(np.diff(crossings))
    expected = 2 * np.pi * np.sqrt((0.05 + 2.0 * 0.25) / (2.0 * 9.81 * 0.5))
    assert period == pytest.approx(expected, rel=1e-5)


def test_a_pendulum_swings_over_the_top_without_a_singular_configuration():
    """A rod with both offsets nonzero (rx, ry parameters), started near the top: it passes
    the horizontal again and again, where a solution that divided by a coefficient such as
    ry*cos(phi) would break down. The angle from the downward vertical, psi = phi +
    atan2(rx, -ry), obeys psi'' = -(g/L) sin(psi) with L = |(rx, ry)|."""
    m_ = ComponentModel("pendulum")
    w, g, hinge, rod, bob = m_.add(World("world"), Fixed("ground"), Revolute("hinge"),
                                   FixedTranslation("rod", rx=0.3, ry=-0.4),
                                   Body("bob", m=1.0, I=0.0))
    chain(m_, (g.frame, hinge.frame_a), (hinge.frame_b, rod.frame_a),
          (rod.frame_b, bob.frame_a))
    offset, length = np.arctan2(0.3, 0.4), 0.5
    t = np.linspace(0, 5, 501)
    res = m_.system().simulate(t, x0={"hinge_phi": np.radians(170) - offset}, rtol=1e-10,
                               atol=1e-12)
    reference = solve_ivp(lambda _, y: [y[1], -9.81 / length * np.sin(y[0])], (0, 5),
                          [np.radians(170), 0.0], t_eval=t, rtol=1e-11, atol=1e-12)
    psi = res["hinge_phi"] + offset
    assert np.count_nonzero(np.diff(np.sign(np.cos(psi)))) >= 4  # through the horizontal
    np.testing.assert_allclose(psi, reference.y[0], atol=1e-6)


def test_a_damped_pendulum_balances_its_energy():
    """The hinge's flange drives a rotational damper: stored energy goes into the damper."""
    m = pendulum(use_flange=True, m="m", I="I")
    damper, housing = m.add(rot.Damper("bearing", d="d"), rot.Fixed("housing"))
    chain(m, (m.hinge.flange_a, damper.flange_b), (damper.flange_a, housing.flange))
    params = {"m": 1.0, "I": 0.02, "l": 0.4, "g": 9.81, "d": 0.05}
    res = m.system().simulate(np.linspace(0, 5, 5001), x0={"hinge_phi": 1.0}, params=params,
                              rtol=1e-11, atol=1e-12)
    balance = res.energy_balance()
    assert balance.dissipated[-1] > 0.3 * (balance.stored[0] - balance.stored.min())
    assert balance.relative_residual < 1e-6


def test_a_free_body_on_a_spring_damper_balances_its_energy_and_spins_freely():
    m = ComponentModel("bouncer")
    w, g, sd, body = m.add(gravity(), ground(), SpringDamper("sd", c="c", d="d",
                                                             s_unstretched="s0"),
                           Body("body", m="m", I="I"))
    chain(m, (g.frame, sd.frame_a), (sd.frame_b, body.frame_a))
    system = m.system()
    assert len(system.states) == 6
    params = {"c": 40.0, "d": 0.3, "s0": 0.5, "m": 1.0, "I": 0.1, "g": 9.81}
    res = system.simulate(np.linspace(0, 4, 4001), x0={"body_x": 0.4, "body_y": -0.6,
                                                        "body_vx": 1.0, "body_w": 2.0},
                          params=params, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(res["body_w"], 2.0, rtol=1e-9)
    balance = res.energy_balance()
    assert balance.dissipated[-1] > 0.1
    assert balance.relative_residual < 1e-6


def test_a_body_hangs_on_a_spring_where_the_hand_calculation_says():
    """At rest straight below the anchor, stretched to s0 + m g / c: no force left."""
    m = ComponentModel("hanging")
    w, g, k, body = m.add(World("world"), Fixed("ground"), Spring("k", c=40.0, s_unstretched=0.5),
                          Body("body", m=2.0, I=0.1))
    chain(m, (g.frame, k.frame_a), (k.frame_b, body.frame_a))
    system = m.system()
    rest = {p: v for p, v in system.params.items()} | {x: 0 for x in system.states}
    rest[sp.Symbol("body_y")] = -(0.5 + 2.0 * 9.81 / 40.0)
    assert [float(e.xreplace(rest)) for e in system.f] == pytest.approx([0] * 6, abs=1e-12)


def test_a_world_force_drives_a_free_body_with_one_input_per_component():
    m = ComponentModel("pushed")
    w, body, push = m.add(World("world", g=0.0), Body("body", m=2.0, I=0.5),
                          WorldForce("push", tau=0.0))
    m.connect(push.frame_b, body.frame_a)
    system = m.system()
    assert [u.name for u in system.inputs] == ["push_fx", "push_fy"]
    rates = dict(zip((s.name for s in system.states), system.f))
    point = numbers({"push_fx": 3.0, "push_fy": -1.0}) | {
        p: v for p, v in system.params.items() if v is not None}
    assert float(rates["body_vx"].xreplace(point)) == pytest.approx(1.5)
    assert float(rates["body_vy"].xreplace(point)) == pytest.approx(-0.5)
    assert float(rates["body_w"].xreplace(point)) == 0


def test_a_torque_spins_a_free_body_and_supplies_its_power():
    m = ComponentModel("spun")
    w, body, motor = m.add(World("world", g=0.0), Body("body", m=2.0, I="I"), Torque("motor"))
    m.connect(motor.frame_b, body.frame_a)
    system = m.system()
    rates = dict(zip((s.name for s in system.states), system.f))
    assert rates["body_w"] == sp.Symbol("motor") / sp.Symbol("I")
    assert system.energy.supplied["motor"] == sp.Symbol("motor") * sp.Symbol("body_w")


def test_a_slider_on_a_spring_through_the_prismatic_flange_oscillates_at_sqrt_c_over_m():
    """A block on a horizontal rail (numeric defaults), its flange on a translational spring:
    order 2 in the joint coordinates, eigenvalues +-j sqrt(c/m)."""
    m = ComponentModel("slider")
    w, g, rail, block = m.add(World("world"), Fixed("ground"), Prismatic("rail", use_flange=True),
                              Body("block", m=2.0, I=0.1))
    spring, wall = m.add(tr.Spring("k", c=50.0), tr.Fixed("wall"))
    chain(m, (g.frame, rail.frame_a), (rail.frame_b, block.frame_a),
          (rail.flange_a, spring.flange_b), (spring.flange_a, wall.flange))
    system = m.system()
    assert system.states == list(sp.symbols("rail_s rail_v"))
    eig = np.sort(np.linalg.eigvals(system.linearize().numeric().A).imag)
    np.testing.assert_allclose(eig, [-5.0, 5.0], rtol=1e-12)


# --- a double pendulum ------------------------------------------------------------------------

def test_double_pendulum_has_order_four_and_equals_lagrange():
    """Two bodies with inertia on rods; the second joint's angle is relative to the first."""
    m = ComponentModel("double")
    w, g, j1, rod1, b1 = m.add(gravity(), ground(), Revolute("j1"),
                               FixedTranslation("rod1", rx="0", ry="-l1"),
                               Body("b1", m="m1", I="I1"))
    j2, rod2, b2 = m.add(Revolute("j2"), FixedTranslation("rod2", rx="0", ry="-l2"),
                         Body("b2", m="m2", I="I2"))
    chain(m, (g.frame, j1.frame_a), (j1.frame_b, rod1.frame_a), (rod1.frame_b, b1.frame_a),
          (b1.frame_a, j2.frame_a), (j2.frame_b, rod2.frame_a), (rod2.frame_b, b2.frame_a))
    ours = m.system()
    assert ours.states == list(sp.symbols("j1_phi j1_w j2_phi j2_w"))
    a, b, ad, bd = sp.symbols("j1_phi j2_phi j1_phi_dot j2_phi_dot")
    m1, m2, l1, l2, i1, i2, g_ = sp.symbols("m1 m2 l1 l2 I1 I2 g")
    p1 = (l1 * sp.sin(a), -l1 * sp.cos(a))
    p2 = (p1[0] + l2 * sp.sin(a + b), p1[1] - l2 * sp.cos(a + b))

    def speed2(p):
        return sum((c.diff(a) * ad + c.diff(b) * bd)**2 for c in p)

    T = m1 * speed2(p1) / 2 + m2 * speed2(p2) / 2 + i1 * ad**2 / 2 + i2 * (ad + bd)**2 / 2
    reference = bs.lagrangian([a, b], T=T, V=g_ * (m1 * p1[1] + m2 * p2[1]))
    rename = {ad: sp.Symbol("j1_w"), bd: sp.Symbol("j2_w")}
    params = {"m1": 1.2, "m2": 0.7, "l1": 0.5, "l2": 0.3, "I1": 0.02, "I2": 0.01, "g": 9.81}
    assert_same_rates(ours, reference, rename, params, [-3] * 4, [3] * 4)


# --- the double inverted pendulum on a cart ---------------------------------------------------

def double_inverted_pendulum():
    m = ComponentModel("dip")
    w, g, rail, cart, push = m.add(gravity(), ground(),
                                   Prismatic("rail", use_flange=True, rx="1", ry="0"),
                                   Body("cart", m="M", I="0"), tr.Force("F"))
    j1, rod1, b1 = m.add(Revolute("j1"), FixedTranslation("rod1", rx="0", ry="l1"),
                         Body("b1", m="m1", I="0"))
    j2, rod2, b2 = m.add(Revolute("j2"), FixedTranslation("rod2", rx="0", ry="l2"),
                         Body("b2", m="m2", I="0"))
    chain(m, (g.frame, rail.frame_a), (rail.frame_b, cart.frame_a), (push.flange, rail.flange_a),
          (cart.frame_a, j1.frame_a), (j1.frame_b, rod1.frame_a), (rod1.frame_b, b1.frame_a),
          (b1.frame_a, j2.frame_a), (j2.frame_b, rod2.frame_a), (rod2.frame_b, b2.frame_a))
    return m


def lagrangian_double_inverted_pendulum():
    """Angles counter-clockwise from upright, the second one relative to the first."""
    x, a, b, xd, ad, bd = sp.symbols("rail_s j1_phi j2_phi rail_s_dot j1_phi_dot j2_phi_dot")
    M, m1, m2, l1, l2, g = sp.symbols("M m1 m2 l1 l2 g")
    p1 = (x - l1 * sp.sin(a), l1 * sp.cos(a))
    p2 = (p1[0] - l2 * sp.sin(a + b), p1[1] + l2 * sp.cos(a + b))

    def speed2(p):
        return sum((c.diff(x) * xd + c.diff(a) * ad + c.diff(b) * bd)**2 for c in p)

    T = M * xd**2 / 2 + m1 * speed2(p1) / 2 + m2 * speed2(p2) / 2
    return bs.lagrangian([x, a, b], T=T, V=g * (m1 * p1[1] + m2 * p2[1]),
                         forces={x: sp.Symbol("F")}, inputs=["F"])


DIP = {"M": 1.0, "m1": 0.3, "m2": 0.2, "l1": 0.6, "l2": 0.4, "g": 9.81}


def test_double_inverted_pendulum_on_a_cart_has_order_six_equal_to_lagrange_and_upright_modes():
    ours, reference = double_inverted_pendulum().system(), lagrangian_double_inverted_pendulum()
    assert ours.states == list(sp.symbols("rail_s rail_v j1_phi j1_w j2_phi j2_w"))
    assert not ours.is_dae and [u.name for u in ours.inputs] == ["F"]
    rename = dict(zip(sp.symbols("rail_s_dot j1_phi_dot j2_phi_dot"),
                      sp.symbols("rail_v j1_w j2_w")))
    assert_same_rates(ours, reference, rename, DIP, [-1, -1, -2, -2, -2, -2, -3],
                      [1, 1, 2, 2, 2, 2, 3])
    upright = ours.f.xreplace({s: 0 for s in ours.states} | numbers(DIP) | {ours.inputs[0]: 0})
    assert all(float(v) == 0 for v in upright)  # defined, and at rest, upright
    eig = np.sort_complex(np.linalg.eigvals(ours.linearize().numeric(DIP).A))
    expected = np.sort_complex(np.linalg.eigvals(reference.linearize().numeric(DIP).A))
    np.testing.assert_allclose(eig, expected, atol=1e-8)
    assert np.max(eig.real) > 1  # upright is unstable


def test_double_inverted_pendulum_with_numeric_geometry_is_defined_upright():
    """The same cart and rods with numbers for the geometry (rx = 0 is a true zero at the
    engine's reference point): still defined at rest upright, with the same modes."""
    m = ComponentModel("dip_numbers")
    w, g, rail, cart, push = m.add(World("world"), Fixed("ground"),
                                   Prismatic("rail", use_flange=True, rx=1.0, ry=0.0),
                                   Body("cart", m=1.0, I=0.0), tr.Force("F"))
    j1, rod1, b1 = m.add(Revolute("j1"), FixedTranslation("rod1", rx=0.0, ry=0.6),
                         Body("b1", m=0.3, I=0.0))
    j2, rod2, b2 = m.add(Revolute("j2"), FixedTranslation("rod2", rx=0.0, ry=0.4),
                         Body("b2", m=0.2, I=0.0))
    chain(m, (g.frame, rail.frame_a), (rail.frame_b, cart.frame_a), (push.flange, rail.flange_a),
          (cart.frame_a, j1.frame_a), (j1.frame_b, rod1.frame_a), (rod1.frame_b, b1.frame_a),
          (b1.frame_a, j2.frame_a), (j2.frame_b, rod2.frame_a), (rod2.frame_b, b2.frame_a))
    ours = m.system()
    defaults = {p: v for p, v in ours.params.items() if v is not None}
    upright = ours.f.xreplace({s: 0 for s in ours.states} | defaults | {ours.inputs[0]: 0})
    assert all(float(v) == 0 for v in upright)
    eig = np.sort_complex(np.linalg.eigvals(ours.linearize().numeric().A))
    expected = np.sort_complex(np.linalg.eigvals(
        lagrangian_double_inverted_pendulum().linearize().numeric(DIP).A))
    np.testing.assert_allclose(eig, expected, atol=1e-8)


# --- a closed kinematic loop ------------------------------------------------------------------

def slider_crank():
    """Crank (length 0.1, point mass 1 at its end) on a hinge, connecting rod (length 0.3,
    point mass 0.5 at its end) whose end slides along x: the loop closes at the slider."""
    m = ComponentModel("slider_crank")
    w, ground, crank_j, crank, crank_b = m.add(
        World("world"), Fixed("ground"), Revolute("crank_j"),
        FixedTranslation("crank", rx=0.1, ry=0.0), Body("crank_b", m=1.0, I=0.0))
    rod_j, rod, rod_b = m.add(Revolute("rod_j"), FixedTranslation("rod", rx=0.3, ry=0.0),
                              Body("rod_b", m=0.5, I=0.0))
    slide_j, slider, guide = m.add(Revolute("slide_j"), Prismatic("slider", rx=1.0, ry=0.0),
                                   Fixed("guide"))
    chain(m, (ground.frame, crank_j.frame_a), (crank_j.frame_b, crank.frame_a),
          (crank.frame_b, crank_b.frame_a), (crank.frame_b, rod_j.frame_a),
          (rod_j.frame_b, rod.frame_a), (rod.frame_b, rod_b.frame_a),
          (rod.frame_b, slide_j.frame_a), (guide.frame, slider.frame_a),
          (slider.frame_b, slide_j.frame_b))
    return m


def test_a_slider_crank_closes_its_loop_with_one_degree_of_freedom_and_moves_as_lagrange():
    """The loop closure 0.1 sin(phi1) + 0.3 sin(phi1 + phi2) = 0 is nonlinear in every
    joint angle: the rod angle is kept algebraic (Newton on it in an ODE method, or IDA).
    Lagrange with the crank angle: the slider at x = r cos(phi) + sqrt(L^2 - r^2 sin^2)."""
    system = slider_crank().system()
    assert system.states == list(sp.symbols("crank_j_phi crank_j_w"))
    assert [z.name for z in system.algebraic] == ["rod_j_phi"]
    phi, phid = sp.symbols("phi phi_dot")
    xs = 0.1 * sp.cos(phi) + sp.sqrt(0.09 - 0.01 * sp.sin(phi)**2)
    lagrange = bs.lagrangian([phi], T=(1.0 * 0.01 * phid**2 + 0.5 * (xs.diff(phi) * phid)**2) / 2,
                             V=1.0 * 9.81 * 0.1 * sp.sin(phi))
    t = np.linspace(0, 2, 201)
    start = 0.5
    rod = -start - np.arcsin(-np.sin(start) / 3)  # closes the loop
    reference = lagrange.simulate(t, x0={"phi": start, "phi_dot": 2.0}, rtol=1e-10,
                                  atol=1e-12)
    for method in ("LSODA", "IDA"):
        res = system.simulate(t, x0={"crank_j_phi": start, "crank_j_w": 2.0},
                              z0={"rod_j_phi": rod}, method=method, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(res["crank_j_phi"], reference["phi"], atol=1e-6)
        assert res.energy_balance().relative_residual < 1e-6


def test_a_four_bar_linkage_closes_two_nonlinear_constraints_and_conserves_energy():
    """Crank 0.1 on the ground hinge, coupler 0.35, rocker 0.3 on a hinge 0.4 away: the
    closure fixes the coupler and rocker angles (kept algebraic); the crank turns over under
    gravity with its energy conserved and the loop closed, on LSODA (Newton) and on IDA."""
    m = ComponentModel("four_bar")
    w, ground, pivot = m.add(World("world"), Fixed("ground"), Fixed("pivot", x=0.4))
    j1, crank, b1 = m.add(Revolute("j1"), FixedTranslation("crank", rx=0.1, ry=0.0),
                          Body("b1", m=1.0, I=0.001))
    j2, coupler, b2 = m.add(Revolute("j2"), FixedTranslation("coupler", rx=0.35, ry=0.0),
                            Body("b2", m=0.5, I=0.002))
    j4, rocker, b3, j3 = m.add(Revolute("j4"), FixedTranslation("rocker", rx=0.3, ry=0.0),
                               Body("b3", m=0.8, I=0.003), Revolute("j3"))
    chain(m, (ground.frame, j1.frame_a), (j1.frame_b, crank.frame_a),
          (crank.frame_b, b1.frame_a), (crank.frame_b, j2.frame_a),
          (j2.frame_b, coupler.frame_a), (coupler.frame_b, b2.frame_a),
          (pivot.frame, j4.frame_a), (j4.frame_b, rocker.frame_a),
          (rocker.frame_b, b3.frame_a), (coupler.frame_b, j3.frame_a),
          (j3.frame_b, rocker.frame_b))
    system = m.system()
    assert system.states == list(sp.symbols("j1_phi j1_w"))
    assert {z.name for z in system.algebraic} == {"j2_phi", "j4_phi"}
    start = 1.0  # the coupler's far end where the circles about B and D meet, above
    B, D = np.array([0.1 * np.cos(start), 0.1 * np.sin(start)]), np.array([0.4, 0.0])
    d = np.linalg.norm(D - B)
    along = (0.35**2 - 0.3**2 + d**2) / (2 * d)
    e = (D - B) / d
    C = B + along * e + np.sqrt(0.35**2 - along**2) * np.array([-e[1], e[0]])
    z0 = {"j2_phi": np.arctan2(*(C - B)[::-1]) - start, "j4_phi": np.arctan2(*(C - D)[::-1])}
    for method in ("LSODA", "IDA"):
        res = system.simulate(np.linspace(0, 2, 401), x0={"j1_phi": start, "j1_w": 3.0},
                              z0=z0, method=method, rtol=1e-9, atol=1e-11)
        p1, p2, p4 = res["j1_phi"], res["j2_phi"], res["j4_phi"]
        gap = np.hypot(0.1 * np.cos(p1) + 0.35 * np.cos(p1 + p2) - 0.4 - 0.3 * np.cos(p4),
                       0.1 * np.sin(p1) + 0.35 * np.sin(p1 + p2) - 0.3 * np.sin(p4))
        assert np.max(gap) < 1e-7 and np.ptp(p1) > 2 * np.pi * 0.9  # closed; turns over
        assert res.energy_balance().relative_residual < 1e-6


def test_a_chain_of_six_rods_keeps_its_large_loop_for_newton_and_moves_as_lagrange():
    """Six uniform rods on hinges: the loop of joint forces and accelerations is too large
    to solve symbolically, so it stays algebraic (linear residuals, Newton in the generated
    code); the motion equals the Lagrangian chain and the energy is conserved."""
    n, mass, length = 6, 1.0, 0.5
    inertia = mass * length**2 / 12
    m = ComponentModel("rods")
    m.add(World("world"))
    previous = m.add(Fixed("ground")).frame
    for i in range(1, n + 1):
        joint, upper, body, lower = m.add(
            Revolute(f"j{i}"), FixedTranslation(f"a{i}", rx=0.0, ry=-length / 2),
            Body(f"b{i}", m=mass, I=inertia), FixedTranslation(f"c{i}", rx=0.0, ry=-length / 2))
        chain(m, (previous, joint.frame_a), (joint.frame_b, upper.frame_a),
              (upper.frame_b, body.frame_a), (body.frame_a, lower.frame_a))
        previous = lower.frame_b
    system = m.system()
    assert len(system.states) == 2 * n and system.is_dae
    qs = sp.symbols(f"q1:{n + 1}")
    bodies, x, y = [], 0, 0
    for q in qs:  # absolute angles: the joints measure their differences
        cx, cy = x + length / 2 * sp.sin(q), y - length / 2 * sp.cos(q)
        bodies.append(RigidBody2D(mass, inertia, x=cx, y=cy, angle=q))
        x, y = x + length * sp.sin(q), y - length * sp.cos(q)
    lagrange = bs.lagrangian(list(qs), T=bodies, V=[weight(*bodies)])
    t = np.linspace(0, 1, 101)
    ours = system.simulate(t, x0={"j1_phi": 0.4, "j3_phi": -0.3}, method="LSODA", rtol=1e-9,
                           atol=1e-11)
    absolute = [0.4, 0.4] + [0.1] * (n - 2)
    reference = lagrange.simulate(t, x0=dict(zip(map(str, qs), absolute)), params={"g": 9.81},
                                  rtol=1e-9, atol=1e-11)
    joints = np.cumsum([ours[f"j{i}_phi"] for i in range(1, n + 1)], axis=0)
    for i in range(n):
        np.testing.assert_allclose(joints[i], reference[f"q{i + 1}"], atol=1e-6)
    assert ours.energy_balance().relative_residual < 1e-6


# --- the crane crab ---------------------------------------------------------------------------

def crane(hook="-l0"):
    """Cart on a rail driven by drum 1 through its rope; the load on a rope paid out by drum
    2 on the cart, swinging from a hinge at the cart. No equation is written by hand.

    The rope is ``l0 + hoist_s`` long: the hook hangs ``l0`` below the end of the paid-out
    length (``hook=0.0``: no hook, the rope is ``hoist_s`` long)."""
    m = ComponentModel("crane")
    w, g = m.add(gravity(), ground())
    rail, cart = m.add(Prismatic("rail", use_flange=True, rx="1", ry="0"),
                       Body("cart", m="m_c", I="0"))
    rp1, drum1, tau1 = m.add(tr.RackAndPinion("rope1", r="r1"), rot.Inertia("drum1", J="J1"),
                             rot.Torque("tau1"))
    swing, rope, hook, load = m.add(Revolute("swing"),
                                    Prismatic("hoist", use_flange=True, rx="0", ry="-1"),
                                    FixedTranslation("hook", rx="0", ry=hook),
                                    Body("load", m="m_l", I="0"))
    rp2, drum2, tau2 = m.add(tr.RackAndPinion("rope2", r="r2"), rot.Inertia("drum2", J="J2"),
                             rot.Torque("tau2"))
    chain(m, (g.frame, rail.frame_a), (rail.frame_b, cart.frame_a),
          (rail.flange_a, rp1.flange_t), (rp1.flange_r, drum1.flange_a),
          (tau1.flange, drum1.flange_b),
          (cart.frame_a, swing.frame_a), (swing.frame_b, rope.frame_a),
          (rope.frame_b, hook.frame_a), (hook.frame_b, load.frame_a),
          (rope.flange_a, rp2.flange_t), (rp2.flange_r, drum2.flange_a),
          (tau2.flange, drum2.flange_b))
    return m


CRANE = {"m_c": 5.0, "m_l": 2.0, "J1": 0.04, "J2": 0.03, "r1": 0.1, "r2": 0.08, "g": 9.81,
         "l0": 0.5}
STATES = sp.symbols("rail_s rail_v swing_phi swing_w hoist_s hoist_v")


def lagrangian_crane():
    """x the cart, theta the swing from the vertical, l0 + l the rope: the drums turn x/r1,
    l/r2."""
    x, th, l, xd, thd, ld = sp.symbols(
        "rail_s swing_phi hoist_s rail_s_dot swing_phi_dot hoist_s_dot")
    m_c, m_l, J1, J2, r1, r2, g, l0 = sp.symbols("m_c m_l J1 J2 r1 r2 g l0")
    tau1, tau2 = sp.symbols("tau1 tau2")
    load = (x + (l0 + l) * sp.sin(th), -(l0 + l) * sp.cos(th))
    v2 = sum((c.diff(x) * xd + c.diff(th) * thd + c.diff(l) * ld)**2 for c in load)
    T = m_c * xd**2 / 2 + J1 * (xd / r1)**2 / 2 + J2 * (ld / r2)**2 / 2 + m_l * v2 / 2
    return bs.lagrangian([x, th, l], T=T, V=m_l * g * load[1],
                         forces={x: tau1 / r1, l: tau2 / r2}, inputs=["tau1", "tau2"])


@pytest.fixture(scope="module")
def crane_system():
    return crane().system()


def test_crane_has_order_six_in_the_joint_coordinates_and_equals_lagrange(crane_system):
    ours = crane_system
    assert ours.states == list(STATES) and not ours.is_dae
    assert [u.name for u in ours.inputs] == ["tau1", "tau2"]
    rename = dict(zip(sp.symbols("rail_s_dot swing_phi_dot hoist_s_dot"),
                      sp.symbols("rail_v swing_w hoist_v")))
    assert_same_rates(ours, lagrangian_crane(), rename, CRANE,
                      [-1, -1, -1, -1, -0.3, -1, -2, -3], [1, 1, 1, 1, 1.5, 1, 2, 3])


def test_the_holding_torque_keeps_the_load_at_rest_exactly(crane_system):
    r2, m_l, g, tau1, tau2 = sp.symbols("r2 m_l g tau1 tau2")
    rest = {s: 0 for s in STATES[1::2]} | {sp.Symbol("swing_phi"): 0, tau1: 0}
    held = crane_system.f.xreplace(rest | {tau2: -r2 * m_l * g})
    assert sp.simplify(held) == sp.zeros(6, 1)
    assert sp.simplify(crane_system.f.xreplace(rest | {tau2: -r2 * m_l * g / 2})) != sp.zeros(6, 1)


def test_without_a_hook_the_rope_length_is_a_state_that_starts_from_zero_safely():
    """With the rope exactly hoist_s long, the all-zero state has a rope of no length; the
    solved model is still defined at rest with a paid-out rope, and holds the load there."""
    system = crane(hook=0.0).system()
    r2, m_l, g, tau1, tau2 = sp.symbols("r2 m_l g tau1 tau2")
    rest = ({s: 0 for s in STATES[1::2]} | {sp.Symbol("swing_phi"): 0, tau1: 0,
                                              sp.Symbol("hoist_s"): 1.0})
    values = {sp.Symbol(k): v for k, v in CRANE.items()}
    held = system.f.xreplace(rest | {tau2: -r2 * m_l * g}).xreplace(values)
    assert all(float(v) == 0 for v in held)
    free = system.f.xreplace(rest | {tau2: 0}).xreplace(values)  # the load falls
    assert float(free[5]) == pytest.approx(2.0 * 9.81 / (2.0 + 0.03 / 0.08**2), rel=1e-12)


def test_crane_energy_is_conserved_with_the_cart_drive_off_and_a_constant_hoist_torque(
        crane_system):
    """Stored energy changes by exactly the hoist torque's work (the drums, the cart, the
    load's kinetic and potential energy all audited from the components)."""
    hoist = -0.9 * CRANE["r2"] * CRANE["m_l"] * CRANE["g"]
    res = crane_system.simulate(
        np.linspace(0, 3, 3001), x0={"swing_phi": 0.4, "hoist_s": 0.5, "rail_v": 0.3,
                                     "swing_w": -0.2},
        params=CRANE, inputs={"tau1": 0.0, "tau2": hoist}, rtol=1e-11, atol=1e-12)
    assert np.ptp(res["swing_phi"]) > 0.3 and np.ptp(res["hoist_s"]) > 0.1
    balance = res.energy_balance()
    assert abs(balance.supplied[-1]) > 0.5 and balance.dissipated[-1] == 0
    assert balance.relative_residual < 1e-7


# --- errors -----------------------------------------------------------------------------------

def test_connecting_a_frame_to_a_translational_port_names_both_ports():
    m = ComponentModel("bad")
    body, mass = m.add(Body("body"), tr.Mass("mass"))
    with pytest.raises(ModelError, match=r"body\.frame_a \(frame: x, y, phi, fx, fy, tau\) "
                                         r"to mass\.flange_a \(translational: s, f\)"):
        m.connect(body.frame_a, mass.flange_a)


@pytest.mark.parametrize("make, message", [
    (lambda: Body("b", m=0.0), "Body 'b': parameter m = 0 must be > 0"),
    (lambda: Body("b", m="-2"), "parameter m = -2 must be > 0"),
    (lambda: Body("b", I=-0.1), "parameter I = -0.1 must be >= 0"),
    (lambda: Prismatic("p", rx=1.0, ry=1.0), r"\(rx, ry\) = \(1, 1\) must be a unit vector"),
    (lambda: World("world", nx=0.0, ny=0.0), "must be a unit vector"),
    (lambda: SpringDamper("k", c=-1.0), "parameter c = -1 must be >= 0"),
    (lambda: Body("b", mass=1.0), "unknown parameter"),
    (lambda: ConnectorType("bad", ("x", "y"), "f"), "2 across and 1 through"),
    (lambda: ConnectorType("bad", "x", "name"), "must be an identifier other than"),
])
def test_bad_parameters_are_errors_naming_the_component(make, message):
    with pytest.raises(ModelError, match=message):
        make()


def test_a_body_without_a_world_leaves_gravity_a_parameter_to_give():
    m = ComponentModel("lonely")
    g, hinge, bob = m.add(Fixed("ground"), Revolute("hinge"), Body("bob"))
    chain(m, (g.frame, hinge.frame_a), (hinge.frame_b, bob.frame_a))
    system = m.system()
    assert system.params[sp.Symbol("world_gx")] is None
    assert system.params[sp.Symbol("world_gy")] is None
