"""Components with ports, and `ComponentModel`: components connected and flattened into one
equation set.

A component writes its own equations in local names (``s``, ``v``, ``flange_a_f``); flattening
prefixes them with the component's path (``mass1_v``, ``motor_Ra_i``), adds the connection
equations (equal across variables, through variables summing to zero at every connection set)
and hands the result to the shared structural engine.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any, ClassVar

import sympy

from ..core.equations import Equation, EquationSet
from ..core.errors import ModelError, ParseError
from ..core.expressions import as_expression, parse_expression
from ..core.structure import reduce
from ..core.symbols import derivative_symbol, t
from ..core.system import System
from .connectors import ConnectorType, Port, check_compatible
from .equation_model import Sorting, sort_equations

__all__ = ["Component", "ComponentModel", "connect"]


_SELECT = {"default": None, "avoid": "prefer_dependent", "prefer": "prefer_states",
           "always": "always_states"}


def _check_name(name: Any, what: str) -> str:
    if not isinstance(name, str) or not name.isidentifier() or name.startswith("_"):
        raise ModelError(f"{what} name {name!r} must be an identifier (letters, digits, _) "
                         "not starting with '_'")
    return name


class Component:
    """A named model part with ports, parameters and its own acausal equations.

    Subclasses list their `parameters` (name -> default; a default of ``None`` has no value)
    and `signals` (parameters that become an input when not given: named after the component,
    or ``<component>_<parameter>`` when it has several signals),
    and write `build`, which declares ports and variables and adds equations.

    Parameters
    ----------
    name : str
        An identifier; flattened variables are ``<name>_<variable>``.
    **values
        Parameter values: a number (the default of the parameter ``<name>_<parameter>``), a
        sympy expression or expression text (used as is, e.g. ``R="R_a"``), or ``None``.

    Examples
    --------
    A user-defined component, a linear spring written as text:

    >>> from bondsim.components import TRANSLATIONAL
    >>> class MySpring(Component):
    ...     parameters = {"c": 1.0}
    ...     def build(self):
    ...         self.add_port("flange_a", TRANSLATIONAL)
    ...         self.add_port("flange_b", TRANSLATIONAL)
    ...         self.variable("f")
    ...         self.equation("f = c*(flange_b_s - flange_a_s)")
    ...         self.equation("flange_b_f = f")
    ...         self.equation("flange_a_f = -f")
    >>> print(MySpring("k1", c=200).equations[0])
    f = c*(-flange_a_s + flange_b_s)
    """

    parameters: ClassVar[dict[str, Any]] = {}
    signals: ClassVar[tuple[str, ...]] = ()

    def __init__(self, name: str, **values: Any):
        self.name = _check_name(name, type(self).__name__)
        unknown = sorted(set(values) - set(self.parameters))
        if unknown:
            raise ModelError(f"{type(self).__name__} {name!r}: unknown parameter(s) "
                             f"{', '.join(unknown)}; it has {', '.join(self.parameters) or 'none'}")
        self.values = {k: values.get(k, default) for k, default in self.parameters.items()}
        self.ports: dict[str, Port] = {}
        self.states: list[sympy.Symbol] = []
        self.variables: list[sympy.Symbol] = []
        self.selection: dict[sympy.Symbol, str] = {}
        self.energy_terms: dict[str, list[sympy.Expr]] = {}
        self._constants: set[str] = set()
        self.equations: list[Equation] = []
        self.build()

    def build(self) -> None:
        """Declare ports and variables and add the equations (subclasses).

        Called once, by the constructor, after the parameter values are set.

        Examples
        --------
        >>> from bondsim.components.library.translational import Mass
        >>> [str(eq) for eq in Mass("m1").equations][:2]
        ['flange_a_s = s', 'flange_b_s = s']
        """
        raise NotImplementedError

    # --- what build() uses ------------------------------------------------------------------

    def add_port(self, name: str, kind: ConnectorType) -> Port:
        """Declare a port; its variables become unknowns of the component.

        Parameters
        ----------
        name : str
            An identifier; the port's variables are ``<name>_<variable>``.
        kind : ConnectorType
            Its connector (``TRANSLATIONAL``, ``ELECTRICAL``, ...).

        Returns
        -------
        Port

        Examples
        --------
        >>> from bondsim.components.library.electrical import Ground
        >>> Ground("gnd").ports["p"].v
        p_v
        """
        port = Port(self, _check_name(name, "port"), kind)
        self.ports[name] = port
        self.variables += list(port.variables.values())
        return port

    def state(self, name: str, select: str = "default") -> sympy.Symbol:
        """Declare a state, with Modelica's state selection for constrained states.

        Parameters
        ----------
        name : str
        select : {"default", "avoid", "prefer", "always"}
            ``"avoid"`` eliminates it first when states are constrained (a damper's relative
            position), ``"prefer"`` keeps it while another state can go, ``"always"`` never
            eliminates it (a constraint that leaves no other choice is then an error).

        Returns
        -------
        sympy.Symbol
            The state's local symbol.

        Raises
        ------
        ModelError
            For another `select`.

        Examples
        --------
        >>> from bondsim.components.library.translational import Damper
        >>> Damper("d").states, Damper("d").selection
        ([s_rel], {s_rel: 'avoid'})
        """
        if select not in _SELECT:
            raise ModelError(f"{self.name}: state {name!r} has select={select!r}; use one of "
                             f"{', '.join(_SELECT)}")
        symbol = sympy.Symbol(_check_name(name, "state"))
        self.states.append(symbol)
        if select != "default":
            self.selection[symbol] = select
        return symbol

    def energy(self, kind: str, expr: Any) -> None:
        """Declare an energy term for audits.

        Parameters
        ----------
        kind : {"stored", "supplied", "dissipated"}
            Stored energy, or the power supplied to the model or dissipated.
        expr : str or sympy expression
            In local names; ``der()`` of a port's across variable is its rate.

        Raises
        ------
        ModelError
            For another `kind`.

        Examples
        --------
        >>> from bondsim.components.library.electrical import Resistor
        >>> Resistor("R1").energy_terms
        {'dissipated': [R*i**2]}
        """
        if kind not in ("stored", "supplied", "dissipated"):
            raise ModelError(f"{self.name}: energy kind {kind!r} must be 'stored', 'supplied' "
                             "or 'dissipated'")
        if isinstance(expr, str):
            expr = self._parse(expr, any_der=True)
        self.energy_terms.setdefault(kind, []).append(as_expression(expr))

    def variable(self, name: str) -> sympy.Symbol:
        """Declare an algebraic unknown.

        Parameters
        ----------
        name : str

        Returns
        -------
        sympy.Symbol
            Its local symbol.

        Examples
        --------
        >>> from bondsim.components.library.thermal import ThermalConductor
        >>> ThermalConductor("wall").variables[-2:]
        [dT, Q]
        """
        symbol = sympy.Symbol(_check_name(name, "variable"))
        self.variables.append(symbol)
        return symbol

    def param(self, name: str) -> sympy.Symbol:
        """The local symbol of a parameter (its value is put in when flattening).

        Parameters
        ----------
        name : str
            One of the component's `parameters`.

        Returns
        -------
        sympy.Symbol

        Raises
        ------
        ModelError
            For a name that is not a parameter of the component.

        Examples
        --------
        >>> from bondsim.components.library.electrical import Resistor
        >>> Resistor("R1").param("R")
        R
        """
        return sympy.Symbol(self._parameter(name))

    def _parameter(self, name: str) -> str:
        if name not in self.parameters:
            raise ModelError(f"{type(self).__name__} has no parameter {name!r}")
        return name

    def constant(self, name: str) -> sympy.Expr:
        """A parameter whose number is structural (a fixed frame's angle, a joint's axis, a
        rod's zero offset): the number itself in the equations, so the terms it cancels
        vanish, and no parameter of the model. Given as text or sympy, it stays symbolic.

        Parameters
        ----------
        name : str
            One of the component's `parameters`.

        Returns
        -------
        sympy.Expr

        Examples
        --------
        >>> from bondsim.components.planar import Fixed
        >>> [str(eq) for eq in Fixed("ground", x=0.0, y="h").equations][:2]
        ['frame_x = 0.0', 'frame_y = y']
        """
        value = self.values[self._parameter(name)]
        if isinstance(value, (int, float, sympy.Number)) and not isinstance(value, bool):
            self._constants.add(name)
            return as_expression(value)
        return sympy.Symbol(name)

    @staticmethod
    def der(x: sympy.Symbol) -> sympy.Symbol:
        """The time derivative of the state `x`.

        Parameters
        ----------
        x : sympy.Symbol

        Returns
        -------
        sympy.Symbol

        Examples
        --------
        >>> import sympy
        >>> Component.der(sympy.Symbol("v"))
        dv/dt
        """
        return derivative_symbol(x)

    def equation(self, lhs: Any, rhs: Any = 0) -> None:
        """Add ``lhs = rhs`` (sympy), or one equation as text ``"m*der(v) = f"``.

        Parameters
        ----------
        lhs : sympy expression or str
            The left side, or the whole equation as text.
        rhs : sympy expression, number or str, optional
            The right side (default 0).

        Raises
        ------
        ParseError
            For text that is not one equation or names something unknown.

        Examples
        --------
        >>> from bondsim.components.library.electrical import Capacitor
        >>> str(Capacitor("C1").equations[-1])
        'C*dv/dt = i'
        """
        if isinstance(lhs, str):
            sides = lhs.split("=")
            if len(sides) != 2:
                raise ParseError(f"{self.name}: expected one 'lhs = rhs', got {lhs!r}")
            lhs, rhs = (self._parse(side) for side in sides)
        self.equations.append(Equation(as_expression(lhs), as_expression(rhs), self.name))

    def _parse(self, text: str, any_der: bool = False) -> sympy.Expr:
        names = {s.name: s for s in [*self.states, *self.variables]}
        names |= {p: sympy.Symbol(p) for p in self.parameters} | {"t": t}

        def der(name: str) -> sympy.Symbol:
            allowed = self.states + self.variables if any_der else self.states
            if sympy.Symbol(name) not in allowed:
                raise KeyError(f"der({name}): {name} is not a state of {self.name}")
            return derivative_symbol(sympy.Symbol(name))

        return parse_expression(text, names, references={"der": der})

    def __getattr__(self, item: str) -> Port:
        ports = self.__dict__.get("ports")
        if ports is None or item.startswith("__"):
            raise AttributeError(item)
        if item in ports:
            return ports[item]
        raise AttributeError(f"{type(self).__name__} {self.name!r} has no port {item!r}; its "
                             f"ports are {', '.join(ports) or 'none'}")

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"

    # --- flattening ---------------------------------------------------------------------------

    def _flatten(self, path: str, out: _Flat) -> None:
        names: dict[sympy.Symbol, Any] = {}
        for symbol in [*self.states, *self.variables]:
            names[symbol] = out.symbol(f"{path}_{symbol.name}", f"{path}: {symbol.name}")
        for x in [*self.states, *self.variables]:
            names[derivative_symbol(x)] = derivative_symbol(names[x])
        out.eqset.states += [names[x] for x in self.states]
        for x, select in self.selection.items():
            getattr(out.eqset, _SELECT[select]).append(names[x])
        out.eqset.algebraic += [names[v] for v in self.variables]
        for port in self.ports.values():
            pairs = tuple((names[a], names[f]) for a, f in port.pairs)
            out.ports[port] = (pairs, f"{path}.{port.name}")
        for key, value in self.values.items():
            if key in self._constants:
                continue  # its number is in the equations already
            local = sympy.Symbol(key)
            if value is None and key in self.signals:
                name = path if len(self.signals) == 1 else f"{path}_{key}"
                names[local] = out.symbol(name, f"{path}: input {key}")
                out.eqset.inputs.append(names[local])
            elif value is None or isinstance(value, (int, float, sympy.Number)):
                names[local] = out.symbol(f"{path}_{key}", f"{path}: parameter {key}")
                out.eqset.params[names[local]] = value
            else:
                names[local] = as_expression(value)
        for kind, exprs in self.energy_terms.items():
            terms = out.eqset.energy.setdefault(kind, {})
            terms[path] = sympy.Add(*exprs).xreplace(names)
        for eq in self.equations:
            local = f"{path}: {eq}"
            out.eqset.equations.append(
                Equation(eq.lhs.xreplace(names), eq.rhs.xreplace(names), local))


class _Flat:
    """The equation set being assembled, and the global symbols and ports met so far."""

    def __init__(self) -> None:
        self.eqset = EquationSet([], [], [])
        # port -> its (across, through) pairs in flattened names, and its path
        self.ports: dict[Port, tuple[tuple[tuple[sympy.Symbol, sympy.Symbol], ...], str]] = {}
        self.connections: list[tuple[Port, Port]] = []
        self.taken: dict[str, str] = {"t": "time"}

    def symbol(self, name: str, origin: str) -> sympy.Symbol:
        if name in self.taken:
            raise ModelError(f"the flattened name {name!r} of {origin} is also the name of "
                             f"{self.taken[name]}; rename one of the components")
        self.taken[name] = origin
        symbol = sympy.Symbol(name)
        self.eqset.origins[symbol] = origin
        return symbol


def connect(a: Port, b: Port) -> tuple[Port, Port]:
    """Check that two ports can be connected and return them (see `ComponentModel.connect`).

    Parameters
    ----------
    a, b : Port

    Returns
    -------
    (Port, Port)

    Raises
    ------
    ModelError
        When they are not ports of the same connector type.

    Examples
    --------
    >>> from bondsim.components.library.electrical import Ground, Resistor
    >>> connect(Resistor("R1").n, Ground("gnd").p)
    (Port(R1.n, electrical), Port(gnd.p, electrical))
    """
    check_compatible(a, b)
    return a, b


class ComponentModel:
    """Components and their connections; usable itself as a component of a bigger model.

    Parameters
    ----------
    name : str
    components : iterable of Component or ComponentModel, optional
    outputs : mapping, optional
        Output name -> expression (text or sympy) in the flattened names, e.g.
        ``{"P": "emf_v*emf_i"}``.

    Examples
    --------
    A capacitor discharging through a resistor:

    >>> from bondsim.components.library.electrical import Capacitor, Ground, Resistor
    >>> rc = ComponentModel("rc")
    >>> c, r, g = rc.add(Capacitor("C1", C=1e-3), Resistor("R1", R=1e3), Ground("gnd"))
    >>> rc.connect(c.p, r.p); rc.connect(c.n, r.n); rc.connect(r.n, g.p)
    >>> system = rc.system()
    >>> system.states, system.f
    ([C1_v], Matrix([[-C1_v/(C1_C*R1_R)]]))
    >>> system.params
    {C1_C: 0.001, R1_R: 1000.0}
    """

    def __init__(self, name: str, components: Iterable[Component | ComponentModel] = (),
                 outputs: Mapping[str, Any] | None = None):
        self.name = _check_name(name, "ComponentModel")
        self.components: dict[str, Component | ComponentModel] = {}
        self.connections: list[tuple[Port, Port]] = []
        self.ports: dict[str, Port] = {}
        self.outputs: dict[str, Any] = dict(outputs or {})
        self.add(*components)

    def add(self, *components: Component | ComponentModel) -> Any:
        """Add components (in the order their states will take).

        Parameters
        ----------
        *components : Component or ComponentModel

        Returns
        -------
        Component, ComponentModel or tuple
            The one added, or all of them.

        Raises
        ------
        ModelError
            For something else, or a name already taken.

        Examples
        --------
        >>> from bondsim.components.library.electrical import Resistor
        >>> ComponentModel("m").add(Resistor("R1"))
        Resistor('R1')
        """
        for c in components:
            if not isinstance(c, (Component, ComponentModel)):
                raise ModelError(f"model {self.name!r}: {c!r} is not a Component or ComponentModel")
            if c.name in self.components:
                raise ModelError(f"model {self.name!r} already has a component named {c.name!r}")
            self.components[c.name] = c
        return components[0] if len(components) == 1 else components

    def _resolve(self, port: Port | str) -> Port:
        if isinstance(port, Port):
            return port
        owner, _, name = str(port).partition(".")
        if owner not in self.components or not name:
            raise ModelError(f"model {self.name!r}: unknown port {port!r}; write "
                             f"'component.port' with a component of {', '.join(self.components)}")
        component = self.components[owner]
        if name not in component.ports:
            raise ModelError(f"model {self.name!r}: unknown port {port!r}; {owner} has "
                             f"{', '.join(component.ports) or 'no ports'}")
        return component.ports[name]

    def connect(self, a: Port | str, b: Port | str) -> None:
        """Connect two ports of the same connector type.

        Their across variables become equal and the through variables of every connection set
        sum to zero. A port left unconnected is a free end: its through variables are zero, as
        in Modelica.

        Parameters
        ----------
        a, b : Port or str
            Ports, or ``"component.port"``.

        Raises
        ------
        ModelError
            For an unknown port or ports of different connector types.

        Examples
        --------
        >>> from bondsim.components.library.electrical import Ground, Resistor
        >>> m = ComponentModel("m")
        >>> _ = m.add(Resistor("R1"), Ground("gnd"))
        >>> m.connect("R1.n", "gnd.p"); len(m.connections)
        1
        """
        self.connections.append(connect(self._resolve(a), self._resolve(b)))

    def port(self, name: str, inner: Port | str) -> Port:
        """Expose the port of an inner component as this model's port `name`.

        Parameters
        ----------
        name : str
        inner : Port or str
            A port of a component of the model, or ``"component.port"``.

        Returns
        -------
        Port

        Examples
        --------
        >>> from bondsim.components.library.electrical import Resistor
        >>> m = ComponentModel("m")
        >>> _ = m.add(Resistor("R1"))
        >>> m.port("a", "R1.p")
        Port(R1.p, electrical)
        """
        self.ports[_check_name(name, "port")] = self._resolve(inner)
        return self.ports[name]

    def output(self, name: str, expr: Any) -> None:
        """Add an output: an expression (text or sympy) in the flattened names.

        Parameters
        ----------
        name : str
        expr : str or sympy expression

        Examples
        --------
        >>> m = ComponentModel("m")
        >>> m.output("P", "R1_v*R1_i"); m.outputs
        {'P': 'R1_v*R1_i'}
        """
        self.outputs[name] = expr

    def __getattr__(self, item: str) -> Any:
        inner = self.__dict__
        if "components" not in inner or item.startswith("__"):
            raise AttributeError(item)
        if item in inner["ports"]:
            return inner["ports"][item]
        if item in inner["components"]:
            return inner["components"][item]
        raise AttributeError(f"model {self.name!r} has no port or component {item!r}; ports: "
                             f"{', '.join(inner['ports']) or 'none'}; components: "
                             f"{', '.join(inner['components']) or 'none'}")

    def __repr__(self) -> str:
        return f"ComponentModel({self.name!r}, {len(self.components)} components)"

    def _flatten(self, path: str, out: _Flat) -> None:
        for c in self.components.values():
            c._flatten(f"{path}_{c.name}" if path else c.name, out)
        out.connections += self.connections

    def equation_set(self) -> EquationSet:
        """The flattened equations of every component and connection, for the engine.

        Returns
        -------
        EquationSet

        Raises
        ------
        ModelError
            When a connection uses a port outside the model, or names collide.

        Examples
        --------
        >>> from bondsim.components.library.electrical import Capacitor, Ground
        >>> m = ComponentModel("m")
        >>> c, g = m.add(Capacitor("C1"), Ground("gnd"))
        >>> m.connect(c.n, g.p)
        >>> m.equation_set().states
        [C1_v]
        """
        out = _Flat()
        self._flatten("", out)
        parent: dict[Port, Port] = {p: p for p in out.ports}

        def find(p: Port) -> Port:
            while parent[p] is not p:
                parent[p] = parent[parent[p]]
                p = parent[p]
            return p

        for a, b in out.connections:
            for p in (a, b):
                if p not in parent:
                    raise ModelError(f"connect({a}, {b}): {p} belongs to no component of "
                                     f"model {self.name!r}; add its component first")
            parent[find(a)] = find(b)
        sets: dict[Port, list[Port]] = {}
        for p in out.ports:
            sets.setdefault(find(p), []).append(p)
        for group in sets.values():
            members = [out.ports[p] for p in group]
            if len(members) == 1:  # a free end, as in Modelica: nothing flows through it
                pairs, where = members[0]
                out.eqset.equations += [Equation(through, sympy.S.Zero,
                                                 f"port {where}, not connected (free)")
                                        for _, through in pairs]
                continue
            where = f"connect({', '.join(label for _, label in members)})"
            for k, (across, _) in enumerate(members[0][0]):
                for pairs, _ in members[1:]:
                    out.eqset.equations.append(Equation(pairs[k][0], across, where))
                out.eqset.equations.append(
                    Equation(sympy.Add(*(pairs[k][1] for pairs, _ in members)), sympy.S.Zero,
                             where))
        # Names no component declares (a parameter expression's, a World's gravity read by a
        # body without a World) become parameters of the equation set.
        out.eqset.declare_free_parameters()
        known = {s.name: s for s in [*out.eqset.states, *out.eqset.algebraic, *out.eqset.inputs,
                                     *out.eqset.params, t]}
        for name, expr in self.outputs.items():
            value = (parse_expression(expr, known) if isinstance(expr, str)
                     else as_expression(expr))
            out.eqset.outputs[sympy.Symbol(name)] = value
        return out.eqset

    def system(self) -> System:
        """The reduced model as a `System` (structural errors name equations and variables).

        Returns
        -------
        System

        Examples
        --------
        >>> from bondsim.components.library.translational import Fixed, Mass, Spring
        >>> m = ComponentModel("osc")
        >>> wall, k, mass = m.add(Fixed("wall"), Spring("k"), Mass("m"))
        >>> m.connect(wall.flange, k.flange_a); m.connect(k.flange_b, mass.flange_a)
        >>> m.system().states
        [m_s, m_v]
        """
        return reduce(self.equation_set(), name=self.name)

    def sorting(self) -> Sorting:
        """The causal order, algebraic loops, differentiated constraints and model order.

        Examples
        --------
        Two masses joined rigidly are one body: the engine finds the constraint and
        eliminates the second mass's position and velocity.

        >>> from bondsim.components.library.translational import Fixed, Force, Mass, Spring
        >>> model = ComponentModel("two")
        >>> F, m1, m2, k, wall = model.add(Force("F"), Mass("m1"), Mass("m2"), Spring("k"),
        ...                                Fixed("wall"))
        >>> model.connect(F.flange, m1.flange_a); model.connect(m1.flange_b, m2.flange_a)
        >>> model.connect(m2.flange_b, k.flange_a); model.connect(k.flange_b, wall.flange)
        >>> sorting = model.sorting()
        >>> sorting.order, sorting.system.states
        (2, [m1_s, m1_v])
        >>> sorting.constrained  # the position constraint, then the rate law it implies
        ('m2_flange_a_s = m1_flange_b_s', 'dm2_s/dt = m2_v')
        """
        return sort_equations(self.equation_set(), self.name)


def __getattr__(name: str) -> Any:
    if name == "Model":
        import warnings

        warnings.warn("bondsim.components.component.Model is deprecated; use ComponentModel",
                      DeprecationWarning, stacklevel=2)
        return ComponentModel
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
