"""Every threshold and default bondsim uses, in one place.

The values are plain module constants, read where they are used (``config.GRID_POINTS``), so a
user may change one for a session (``bondsim.config.MAX_OUTPUT_POINTS = 10**8``). Nothing here
imports any other part of bondsim.

Examples
--------
>>> import bondsim.config as config
>>> config.GRID_POINTS, config.RTOL, config.ATOL
(1001, 1e-06, 1e-09)
"""

from __future__ import annotations

# --- time responses ---------------------------------------------------------------------------
GRID_POINTS = 1001  # output points when a time argument is a number T (the interval [0, T])
MODEL_T_END = 10.0  # end time of a model file (and the CLI) without [simulation] t_end
MAX_OUTPUT_POINTS = 10_000_000  # output points x variables a result may hold
MAX_EVENTS = 10_000  # event occurrences before a run stops
ZENO_OCCURRENCES = 12  # occurrences of one event before its accumulation is looked for
CHATTER_SWITCHES = 10  # switches in a row, each at once after the last, that make a sliding mode
PIVOT_FAILURE_NEAR = 1e-2  # ... and this close where the solver fails: the failure is the pivot's
CHATTER_GAP = 1e-9  # "at once": within this fraction of the run's span

# --- input signals (checked against a run's time span before it starts) ----------------------
MAX_SIGNAL_SAMPLES = 10_000_000  # noise samples, or sine periods x SIGNAL_POINTS_PER_PERIOD
SIGNAL_POINTS_PER_PERIOD = 10  # solver points a period of a sine needs to be resolved
MAX_SIGNAL_BREAKPOINTS = 100_000  # jumps of an input inside the span (each restarts the solver)
MAX_SIGNAL_TERMS = 10_000  # elementary signals in one input (each evaluated at every step)

# --- solvers (one SolverOptions default set) ---------------------------------------------------
METHOD_ODE = "LSODA"  # default method for explicit state equations
METHOD_DAE = "IDA"  # default method for models that keep algebraic variables
RTOL = 1e-6
ATOL = 1e-9
MAX_STEPS = 500_000  # solver steps in one run before it is a SimulationError
SPARSE_FROM = 100  # unknowns from which Jacobians are handed to solvers sparse
METHOD_AUTO = "auto"  # the default method: chosen per model (bondsim.simulate.choice)
STIFF_FROM = 1e3  # fastest decay rate x time span from which method="auto" takes a stiff method
LSODA_UP_TO = 50  # unknowns up to which method="auto" may take LSODA on the Python route
JIT_FROM = 32  # unknowns from which the CasADi route compiles the right-hand side to C
JIT_CACHE = "~/.cache/bondsim"  # folder of compiled models kept across processes; None: none
JIT_CACHE_MB = 500  # size of that folder beyond which the least recently used are removed

# --- symbolic work -----------------------------------------------------------------------------
DENSE_LIMIT = 10_000  # symbolic matrices with more entries than this stay sparse
EXPLICIT_UP_TO = 8  # additions in a constraint's solution beyond which Pantelides is used
SUBSTITUTED_UP_TO = 20  # additions in a value substituted into other equations
CRAMER_UP_TO = 6  # unknowns of a linear loop solved by the adjugate when coefficients vary
SYMBOLIC_UP_TO = 20_000  # additions in a loop's solution beyond which it stays algebraic
LINEAR_PATH_FROM = 100  # elements from which a linear, loop-free bond graph takes the fast path
EQUILIBRIUM_LINEAR_LIMIT = 12  # unknowns solved symbolically for a linear equilibrium
EQUILIBRIUM_NONLINEAR_LIMIT = 3  # ... and for a nonlinear one
EXACT_POLES_UP_TO = 4  # order up to which poles are given in closed form
LAGRANGE_SYMBOLIC_LIMIT = 3  # coordinates up to which a full mass matrix is inverted symbolically
LAGRANGE_BLOWUP_OPS = 5_000  # operations beyond which a symbolic inverse is abandoned

# --- reading text and files --------------------------------------------------------------------
MAX_EXPRESSION_LENGTH = 10_000  # characters of one expression
MAX_EXPRESSION_DEPTH = 100  # nesting levels of one expression (or of one signal's text)
MAX_EXPRESSION_DIGITS = 100  # digits of an integer written in an expression
MAX_EXPRESSION_EXPONENT = 1000  # largest constant exponent of a power in an expression
MAX_EXPRESSION_SECONDS = 2.0  # time to build one expression (sympy can be slow on constants)
MAX_SIGNAL_LENGTH = 1_000_000  # characters of one signal's text (a table of ~10^4 points)
MAX_FILE_BYTES = 5_000_000  # size of a model file or bond-list text
MAX_LINE_LENGTH = 100_000  # characters of one line
MAX_FIELD_PORTS = 1000  # ports of one multiport field (C:F.1, ...)
MAX_VECTOR_SIZE = 1000  # components of one vector element or junction (C:k[n])
MAX_SUBMODEL_DEPTH = 32  # nesting of submodel instances, and of files read by `use`
MAX_SUBMODEL_STATEMENTS = 1_000_000  # statements of a flattened hierarchical bond graph

# --- thermodynamics (true and pseudo bond graphs) ------------------------------------------------
ENTROPY_PRODUCTION_TOLERANCE = 1e-9  # a production rate below -this x its largest size is flagged
VALVE_REGULARIZATION = 1e-3  # a valve's sqrt law turns linear below this fraction of its pressure
VALVE_UPSTREAM_BLEND = 1e-6  # a valve's convected enthalpy blends the sides below this x pressure
VALVE_BLEND_GUARD = 1e-12  # keeps a valve's upstream blend finite when both temperatures agree

# --- chemistry ----------------------------------------------------------------------------------
CHEMICAL_TEMPERATURE = 298.15  # K: default of the shared temperature T of species and reactions

# --- analysis: identification and frequency domain (issue 18) ---------------------------------
FIT_CORRELATION_LIMIT = 0.999  # |correlation| of two fitted estimates reported as not separable
FIT_SINGULAR_RATIO = 1e-6  # singular value / largest of the scaled sensitivities: unseen direction
CAUSAL_ASSIGNMENTS_LIMIT = 10_000  # causal assignments bg.causal_assignments() enumerates
MAX_DELAY_STRETCHES = 100_000  # stretches (span / shortest delay) of a run with delays
DELAY_HISTORY_POINTS = 41  # stored points per stretch of a run with delays (cubic history)

# --- FMU and C export -------------------------------------------------------------------------
FMU_COMPILE_SECONDS = 120  # time the C compiler may take on one generated FMU
FMU_TOLERANCE = 1e-6  # Co-Simulation FMUs: relative tolerance when the importer gives none
FMU_OPTIMIZATION = "-O2"  # the C compiler's optimization flag for FMU binaries

# --- the browser editor (issue 17) ------------------------------------------------------------
EDIT_MAX_REQUEST_BYTES = 5_000_000  # size of one request body the editor's server reads

# --- events on the CasADi route (issue 15) ----------------------------------------------------
EVENT_SAMPLES = 500  # detection points (at least) of a run with events on the CasADi route
