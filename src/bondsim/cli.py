"""The ``bondsim`` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import sympy

from .bondgraph import BondGraph
from .core.errors import BondsimError

__all__ = ["main", "DEMO"]

#: Mughal Ex. 5.6/5.8, a mass-spring-damper driven by a force
DEMO = """\
# Mughal Ex. 5.6: mass-spring-damper driven by a force F
Se:F -> 1:v
1:v -> I:m
1:v -> R:b
1:v -> C:k      compliance = 1/k
output Fk = e(k)
"""


def _report(graph: BondGraph, out) -> None:
    print(graph.assign_causality(), file=out)
    system = graph.state_equations()
    print("\nState equations", file=out)
    print(system, file=out)
    lin = system.linearize()
    print("\nLinear model", file=out)
    for name, matrix in zip("ABCD", lin):
        print(f"{name} = {sympy.sstr(matrix.tolist())}", file=out)


def _demo(args: argparse.Namespace) -> int:
    print(DEMO)
    _report(BondGraph.from_text(DEMO, name="mass_spring_damper"), sys.stdout)
    return 0


def _equations(args: argparse.Namespace) -> int:
    _report(BondGraph.from_file(args.file), sys.stdout)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``bondsim`` command; returns the exit code.

    Examples
    --------
    >>> main(["demo"])  # doctest: +ELLIPSIS
    # Mughal Ex. 5.6...
    A = [[-b/m, -k], [1/m, 0]]
    ...
    0
    """
    parser = argparse.ArgumentParser(prog="bondsim", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("demo", help="derive a textbook model end to end").set_defaults(
        run=_demo
    )
    equations = commands.add_parser(
        "equations", help="causality, state equations and A, B, C, D of a bond-list file"
    )
    equations.add_argument("file")
    equations.set_defaults(run=_equations)
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except (BondsimError, OSError) as error:
        print(f"bondsim: error: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
