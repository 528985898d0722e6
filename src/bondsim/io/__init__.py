"""Model files and export: TOML models (`load`, `save`), bond-list text, LaTeX.

Examples
--------
>>> model = loads('''
... bondgraph = "Se:E -> 1:a"
... ''', validate=False)
>>> model.graph
<BondGraph with 2 elements, 1 bonds>
"""

from .bond_list import graph_text
from .latex import expression_mathml, to_latex, to_mathml
from .model import SIMULATION_KEYS, Model
from .reading import FORMAT_VERSION, load, loads
from .writing import dumps, save

__all__ = ["Model", "load", "loads", "save", "dumps", "graph_text", "to_latex", "to_mathml",
           "expression_mathml", "FORMAT_VERSION", "SIMULATION_KEYS"]
