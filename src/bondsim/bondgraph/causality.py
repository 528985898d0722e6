"""Causality assignment (the sequential causality assignment procedure, SCAP).

Order: fixed causality (sources, user-fixed elements and bonds), then storage in integral
causality wherever possible, then resistors, then whatever bonds are left; each choice is
propagated through junctions and two-ports at once. A choice that leads to a conflict is undone
and the other tried; fixed causality that conflicts is an error naming both causes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..core.equations import EquationSet
from ..core.errors import CausalityError, ModelError
from ..core.structure import Structure
from .elements import GY, TF, C, Element, I, One, R, Se, Sf, Storage, Zero

if TYPE_CHECKING:
    from .graph import Bond, BondGraph

__all__ = ["CausalityReport", "assign_causality", "algebraic_loops"]


class _Conflict(Exception):
    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


class _Assignment:
    """Strokes under construction: bond number -> name of the element receiving effort."""

    def __init__(self, graph: BondGraph):
        self.graph = graph
        self.receiver: dict[int, str] = {}
        self.cause: dict[int, str] = {}
        self.trail: list[int] = []
        self.bonds_at = {name: graph.bonds_of(name) for name in graph.elements}

    def set(self, bond: Bond, receiver: str, cause: str, via: Element | None = None) -> None:
        current = self.receiver.get(bond.number)
        if current is not None:
            if current != receiver:
                first = self.cause[bond.number]
                if via is None:
                    ends = [self.graph.elements[n] for n in (bond.head, bond.tail)]
                    via = next((e for e in ends if isinstance(e, (Zero, One))), None)
                where = f" at {via.label}" if via is not None else f" on {bond}"
                if isinstance(via, (Zero, One)):
                    what = f" both impose its {'effort' if isinstance(via, Zero) else 'flow'}"
                else:
                    what = " impose contradicting causality"
                raise _Conflict(
                    f"causal conflict{where}: {first} and {cause}{what} ({bond}); remove one "
                    "of them or put a storage or resistor element between them"
                )
            return
        self.receiver[bond.number] = receiver
        self.cause[bond.number] = cause
        self.trail.append(bond.number)
        self._pending.extend((bond.tail, bond.head))

    def choose(self, bond: Bond, receiver: str, cause: str) -> None:
        """Set one stroke and propagate it; undo everything on a conflict and re-raise."""
        mark = len(self.trail)
        self._pending: list[str] = []
        try:
            self.set(bond, receiver, cause)
            while self._pending:
                self._propagate(self.graph.elements[self._pending.pop()])
        except _Conflict:
            for number in self.trail[mark:]:
                del self.receiver[number]
                del self.cause[number]
            del self.trail[mark:]
            raise

    def _propagate(self, element: Element) -> None:
        name = element.name
        bonds = self.bonds_at[name]
        if isinstance(element, (Zero, One)):
            # 0: exactly one bond brings the effort in; 1: exactly one bond takes the effort
            # out (it brings the common flow in).
            def strong(b):
                return (self.receiver[b.number] == name) == isinstance(element, Zero)

            assigned = [b for b in bonds if b.number in self.receiver]
            free = [b for b in bonds if b.number not in self.receiver]
            strongs = [b for b in assigned if strong(b)]
            what = "effort" if isinstance(element, Zero) else "flow"
            if len(strongs) > 1:
                causes = " and ".join(f"{self.cause[b.number]} ({b})" for b in strongs)
                raise _Conflict(f"causal conflict at {element.label}: {causes} both impose "
                                f"its {what}; remove one of them or put a storage or resistor "
                                "element between them")
            if strongs:
                for b in free:
                    self.set(b, b.other(name) if isinstance(element, Zero) else name,
                             self.cause[strongs[0].number], element)
            elif not free:
                causes = ", ".join(sorted({self.cause[b.number] for b in bonds}))
                raise _Conflict(f"causal conflict at {element.label}: no bond imposes its "
                                f"{what} (all are decided by {causes})")
            elif len(free) == 1:
                b = free[0]
                cause = ", ".join(sorted({self.cause[x.number] for x in assigned}))
                self.set(b, name if isinstance(element, Zero) else b.other(name), cause, element)
        elif isinstance(element, (TF, GY)):
            assigned = [b for b in bonds if b.number in self.receiver]
            if not assigned:
                return
            first = assigned[0]
            first_in = self.receiver[first.number] == name
            # TF passes effort through (one port in, one out); GY turns it (both or neither).
            other_in = first_in if isinstance(element, GY) else not first_in
            for b in bonds:
                if b is not first:
                    self.set(b, name if other_in else b.other(name), self.cause[first.number],
                             element)


@dataclass(frozen=True)
class CausalityReport:
    """What the causality assignment decided.

    Attributes
    ----------
    strokes : dict
        Bond number -> name of the element at the stroke end (the one receiving effort).
    integral_causality, derivative_causality : list of str
        Storage element names, in the order they were added.
    algebraic_loops : list of list of str
        The elements of every algebraic loop.
    arbitrary : bool
        True when some stroke was a free (arbitrary) choice.
    arbitrary_choices : list of str
        The elements or bonds whose causality was chosen freely.
    """

    graph: Any = field(repr=False, compare=False)
    strokes: dict[int, str]
    integral_causality: list[str]
    derivative_causality: list[str]
    algebraic_loops: list[list[str]]
    arbitrary: bool
    arbitrary_choices: list[str]

    def stroke(self, bond: Any) -> str:
        """Name of the element at the causal-stroke end of `bond`.

        Parameters
        ----------
        bond : int, Bond or (tail, head)
            The bond's number (1-based), the bond, or the names of its two ends.

        Examples
        --------
        >>> from bondsim import BondGraph
        >>> report = BondGraph.from_text("Se:F -> 1:v\\n1:v -> I:m").assign_causality()
        >>> report.stroke(1), report.stroke(("v", "m"))
        ('v', 'm')
        """
        return self.strokes[self._number(bond)]

    def _number(self, bond: Any) -> int:
        bonds = self.graph.bonds
        if isinstance(bond, int) and 1 <= bond <= len(bonds):
            return bond
        if hasattr(bond, "number"):
            return bond.number
        if isinstance(bond, tuple) and len(bond) == 2:
            for b in bonds:
                if {b.tail, b.head} == set(bond):
                    return b.number
        raise ModelError(f"no bond {bond!r} in the graph")

    def __str__(self) -> str:
        lines = ["Causality"]
        for bond in self.graph.bonds:
            receiver = self.strokes[bond.number]
            end = "head" if receiver == bond.head else "tail"
            lines.append(f"  {bond}: stroke at {receiver} ({end})")
        lines.append(f"  integral causality: {', '.join(self.integral_causality) or 'none'}")
        lines.append(
            f"  derivative causality: {', '.join(self.derivative_causality) or 'none'}"
        )
        loops = "; ".join(", ".join(loop) for loop in self.algebraic_loops)
        lines.append(f"  algebraic loops: {loops or 'none'}")
        choices = ", ".join(self.arbitrary_choices)
        lines.append(f"  arbitrary choices: {choices or 'none'}")
        return "\n".join(lines)


def _fixed(element: Element, bond: Bond) -> str | None:
    """The receiver a one-port's own law fixes (sources, fixed storage and R)."""
    other = bond.other(element.name)
    if isinstance(element, Se):
        return other
    if isinstance(element, Sf):
        return element.name
    return _receiver(element, bond, element.causality)


def _receiver(element: Element, bond: Bond, word: str | None) -> str | None:
    other = bond.other(element.name)
    if word is None:
        return None
    if isinstance(element, C):
        return other if word == "integral" else element.name
    if isinstance(element, I):
        return element.name if word == "integral" else other
    return element.name if word == "effort_in" else other


def _preferred_r(element: R) -> str:
    if element.prefer:
        return element.prefer
    return "effort_in" if element.key == "flow" else "flow_in"


def assign_causality(graph: BondGraph) -> CausalityReport:
    """Run SCAP on a validated graph; see `BondGraph.assign_causality`."""
    assignment = _Assignment(graph)
    arbitrary: list[str] = []

    def try_both(bond: Bond, first: str, cause: str) -> None:
        try:
            assignment.choose(bond, first, cause)
        except _Conflict:
            assignment.choose(bond, bond.other(first), cause)

    one_ports = [e for e in graph.elements.values() if e.ports == 1]
    try:
        for bond in graph.bonds:
            if bond.causality:
                assignment.choose(bond, getattr(bond, bond.causality), str(bond))
        for element in one_ports:
            bond = assignment.bonds_at[element.name][0]
            receiver = _fixed(element, bond)
            if receiver is not None:
                assignment.choose(bond, receiver, element.label)
    except _Conflict as conflict:
        raise CausalityError(conflict.message) from None

    for element in one_ports:
        if isinstance(element, Storage):
            bond = assignment.bonds_at[element.name][0]
            if bond.number not in assignment.receiver:
                preferred = _receiver(element, bond, element.prefer or "integral")
                try_both(bond, preferred, element.label)
    for element in one_ports:
        if isinstance(element, R):
            bond = assignment.bonds_at[element.name][0]
            if bond.number not in assignment.receiver:
                arbitrary.append(element.name)
                try_both(bond, _receiver(element, bond, _preferred_r(element)), element.label)
    for bond in graph.bonds:
        if bond.number not in assignment.receiver:
            arbitrary.append(str(bond))
            first = getattr(bond, bond.prefer) if bond.prefer else bond.head
            try_both(bond, first, str(bond))

    storage = [e for e in one_ports if isinstance(e, Storage)]
    integral, derivative = [], []
    for element in storage:
        bond = assignment.bonds_at[element.name][0]
        wanted = _receiver(element, bond, "integral")
        (integral if assignment.receiver[bond.number] == wanted else derivative).append(
            element.name
        )
    return CausalityReport(
        graph=graph,
        strokes=dict(sorted(assignment.receiver.items())),
        integral_causality=integral,
        derivative_causality=derivative,
        algebraic_loops=[],
        arbitrary=bool(arbitrary),
        arbitrary_choices=arbitrary,
    )


def algebraic_loops(graph: BondGraph, eqset: EquationSet,
                    structure: Structure) -> list[list[str]]:
    """The elements of each algebraic loop the shared structural engine found in `eqset`."""
    loops = []
    for block in structure.loops:
        names = dict.fromkeys(eqset.equations[i].origin.split(":", 1)[1]
                              for i in block.equations)
        loops.append([n for n in names if not isinstance(graph.elements[n], (Zero, One))])
    return loops
