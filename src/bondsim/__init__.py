"""bondsim: model, simulate, analyse and control multi-domain physical systems.

Examples
--------
>>> import bondsim as bs
>>> bg = bs.BondGraph.from_text('''
...     Se:F -> 1:v
...     1:v -> I:m
...     1:v -> R:b
...     1:v -> C:k      compliance = 1/k
... ''')
>>> print(bg.state_equations())
System: 2 states [p_m, q_k], 1 input [F], 0 outputs []
  dp_m/dt = F - b*p_m/m - k*q_k
  dq_k/dt = p_m/m
"""

from . import config
from .bondgraph import (
    GY,
    MGY,
    MTF,
    RS,
    TF,
    Bond,
    BondGraph,
    C,
    CausalityReport,
    CField,
    De,
    Df,
    Dp,
    Dq,
    I,
    ICField,
    IField,
    MSe,
    MSf,
    One,
    R,
    RField,
    Se,
    Sf,
    Valve,
    Zero,
    ideal_gas_energy,
    open_gas_energy,
)
from .bondgraph.blocks import PID as PIDBlock
from .bondgraph.blocks import Delay, Gain, Integrator, Limit, Sum, TransferFunction
from .bondgraph.chemical import Ce, Re
from .bondgraph.reactions import ReactionNetwork, reaction_network
from .core.energy import Energy, Entropy
from .core.errors import (
    BondsimError,
    CausalityError,
    ConvergenceError,
    DesignError,
    MissingDependency,
    ModelError,
    ParseError,
    SimulationError,
    StructureError,
)
from .core.symbols import t
from .core.system import LinearSystem, System
from .io import Model, load, save
from .simulate.events import Event
from .simulate.options import SolverOptions
from .simulate.result import SimResult

__version__ = "0.1.0"

# back ends and the Lagrangian front end load on first use, keeping `import bondsim` light
_ANALYSIS = (
    "modes", "stability", "step_info", "equilibrium", "minimal", "kalman_decomposition",
    "controllability_matrix", "observability_matrix", "transfer_function", "zpk", "bode",
    "pole_zero_map", "Mode", "Stability", "StepInfo", "Response",
    # analysis (issue 18)
    "margins", "nyquist", "nichols", "root_locus", "pade", "Margins", "NyquistResponse",
    "NicholsResponse", "RootLocus", "fit", "FitResult", "impedance", "admittance", "thevenin",
    "norton", "is_passive", "PortEquivalent", "Passivity", "pade_approximation",
)
_LAGRANGE = (
    "lagrangian", "hamiltonian", "to_hamiltonian", "LagrangianModel", "HamiltonianModel",
    "PortHamiltonian",
)
_CONTROL = (
    "place", "acker", "lqr", "reference_gain", "state_feedback", "integral_action", "observer",
    "reduced_observer", "compensator", "PID", "PI", "PD", "lead_lag", "saturation",
    "interconnect", "feedback", "series", "parallel", "tune_pid", "optimize_response",
    "Envelope", "gain_schedule", "delay",
)
_HYBRID = ("HybridSystem", "HybridMode", "Transition", "HybridResult", "simulate_hybrid")
_LAZY = (dict.fromkeys(_ANALYSIS, "analysis") | dict.fromkeys(_LAGRANGE, "lagrange")
         | dict.fromkeys(_CONTROL, "control") | {"EquationModel": "components"}
         | {"BondGraphComponent": "components"} | dict.fromkeys(_HYBRID, "simulate.hybrid")
         # latency: sweeps (multiprocessing) and drawing load on first use too
         | dict.fromkeys(("sweep", "SweepTable"), "simulate.sweep") | {"draw": "viz.drawing"})


_SUBPACKAGES = ("signals", "analysis", "control", "lagrange", "components", "simulate", "io",
                "export", "viz", "edit", "bondgraph", "core")


def __getattr__(name: str):
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    if name in _SUBPACKAGES:  # `bs.signals.sine` without an `import bondsim.signals` first
        from importlib import import_module

        return import_module(f".{name}", __name__)
    raise AttributeError(f"module 'bondsim' has no attribute {name!r}")


__all__ = [
    "BondGraph", "Bond", "CausalityReport", "Se", "Sf", "MSe", "MSf", "R", "C", "I", "TF",
    "GY", "MTF", "MGY", "Zero", "One", "De", "Df", "Dq", "Dp", "System", "LinearSystem",
    "BondsimError", "ModelError", "CausalityError", "ParseError", "SimulationError",
    "StructureError", "ConvergenceError", "DesignError", "MissingDependency", "Energy",
    "SolverOptions", "config", "t",
    "Event", "SimResult", "Model", "load", "save", *_LAZY,
    "Entropy", "RS", "Valve", "ideal_gas_energy", "open_gas_energy",
    "CField", "IField", "RField", "ICField",
    "Ce", "Re", "reaction_network", "ReactionNetwork",
    # signal blocks of a bond graph (bondgraph/blocks.py); bs.PID is the controller System of
    # bondsim.control, so the PID block is bs.PIDBlock
    "Gain", "Sum", "Integrator", "TransferFunction", "PIDBlock", "Limit", "Delay",
]
