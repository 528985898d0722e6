"""The partial interfaces users build components on, and the ComponentModel name."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import sympy as sp

import bondsim.components as bc
from bondsim.components import (
    ComponentModel,
    OnePort,
    PartialCompliant,
    PartialElement1D,
    PartialRotationalCompliant,
    PartialTwoPort,
)
from bondsim.components.library import electrical as el
from bondsim.components.library import hydraulic as hy
from bondsim.components.library import rotational as rot
from bondsim.components.library import thermal as th
from bondsim.components.library import translational as tr
from bondsim.core.errors import ModelError


class Conductance(OnePort):
    """A user's linear conductance i = G*v."""

    parameters = {"G": 1.0}

    def build(self):
        super().build()
        self.equation(self.i, self.param("G") * self.v)
        self.energy("dissipated", "v*i")


class CubicSpring(PartialCompliant):
    """A user's hardening spring f = c*s_rel + c3*s_rel**3."""

    parameters = {"c": 1.0, "c3": 0.0}

    def build(self):
        super().build()
        self.equation(self.f, self.param("c") * self.s_rel + self.param("c3") * self.s_rel**3)
        self.energy("stored", "c*s_rel**2/2 + c3*s_rel**4/4")


def test_user_one_port_rc_discharge():
    """C discharging through a user conductance G: v(t) = v0*exp(-G t/C) (closed form)."""
    rc = ComponentModel("rc")
    c, g, gnd = rc.add(el.Capacitor("C1", C=2.0), Conductance("G1", G=0.5), el.Ground("gnd"))
    rc.connect(c.p, g.p)
    rc.connect(c.n, g.n)
    rc.connect(g.n, gnd.p)
    system = rc.system()
    assert [s.name for s in system.states] == ["C1_v"]
    assert sp.simplify(system.f[0] + sp.Symbol("G1_G") * sp.Symbol("C1_v") / sp.Symbol("C1_C")) \
        == 0
    t = np.linspace(0, 4, 41)
    res = system.simulate(t, x0={"C1_v": 3.0}, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res["C1_v"], 3.0 * np.exp(-0.5 * t / 2.0), rtol=1e-7)


def test_user_compliant_spring_matches_library_spring_when_linear():
    """With c3 = 0 the user spring gives the library spring's oscillator: omega^2 = c/m."""
    def oscillator(spring):
        m = ComponentModel("osc")
        wall, k, mass = m.add(tr.Fixed("wall"), spring, tr.Mass("m", m=4.0))
        m.connect(wall.flange, k.flange_a)
        m.connect(k.flange_b, mass.flange_a)
        return m.system()

    mine = oscillator(CubicSpring("k", c=100.0))
    library = oscillator(tr.Spring("k", c=100.0))
    assert mine.states == library.states
    lin = mine.linearize(params={}).A
    eig = np.linalg.eigvals(np.array(lin, dtype=float))
    np.testing.assert_allclose(sorted(abs(eig.imag)), [5.0, 5.0], rtol=1e-12)  # sqrt(100/4)


def test_user_cubic_spring_conserves_energy():
    m = ComponentModel("duffing")
    wall, k, mass = m.add(tr.Fixed("wall"), CubicSpring("k", c=1.0, c3=2.0),
                          tr.Mass("m", m=1.0))
    m.connect(wall.flange, k.flange_a)
    m.connect(k.flange_b, mass.flange_a)
    system = m.system()
    res = system.simulate(np.linspace(0, 10, 201), x0={"m_s": 0.5, "m_v": 0.0},
                          rtol=1e-10, atol=1e-12)
    s, v = res["m_s"], res["m_v"]
    energy = v**2 / 2 + s**2 / 2 + 2.0 * s**4 / 4
    np.testing.assert_allclose(energy, energy[0], rtol=1e-7)


@pytest.mark.parametrize("cls, base", [
    (el.Resistor, OnePort), (el.Capacitor, OnePort), (el.Inductor, OnePort),
    (el.VoltageSource, OnePort), (el.CurrentSource, OnePort), (el.EMF, OnePort),
    (tr.Spring, PartialCompliant), (tr.Damper, PartialCompliant),
    (rot.Spring, PartialRotationalCompliant), (rot.Damper, PartialRotationalCompliant),
    (hy.Orifice, PartialTwoPort), (hy.LinearOrifice, PartialTwoPort),
    (hy.PipeInertance, PartialTwoPort), (th.ThermalConductor, PartialElement1D),
])
def test_library_components_extend_the_public_partials(cls, base):
    assert issubclass(cls, base)
    assert base.__doc__ and "Examples" in base.__doc__


def test_partial_state_variables_and_selection():
    """A damper's relative position is a state to eliminate first; an inductor's current a
    plain state; both come from `state_variables`."""
    assert tr.Damper("d").selection == {sp.Symbol("s_rel"): "avoid"}
    assert el.Inductor("L").states == [sp.Symbol("i")] and el.Inductor("L").selection == {}


def test_partial_rejects_unknown_state_variables():
    class Bad(OnePort):
        state_variables = ("w",)

        def build(self):
            super().build()

    with pytest.raises(ModelError, match="state_variables"):
        Bad("bad")


def test_model_is_a_deprecated_alias_of_component_model():
    """`bondsim.components.Model` still works, with a DeprecationWarning: the name is
    io.Model's."""
    with pytest.warns(DeprecationWarning, match="ComponentModel"):
        alias = bc.Model
    assert alias is ComponentModel
    with pytest.warns(DeprecationWarning):
        from bondsim.components import Model  # noqa: F401
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert bc.ComponentModel is ComponentModel
    with pytest.raises(AttributeError):
        bc.NoSuchThing  # noqa: B018
