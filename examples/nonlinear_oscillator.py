"""A mass on a hardening (cubic) spring with quadratic drag, and its linearization at rest.

C:spring effort = k*q + k3*q**3 and R:drag effort = cd*f*abs(f) give
dp/dt = F - cd*(p/m)*|p/m| - k*q - k3*q**3, dq/dt = p/m; at rest the model is the linear
mass-spring with A = [[0, -k], [1/m, 0]].
"""

import bondsim as bs

bg = bs.BondGraph.from_text("""
    Se:F -> 1:v
    1:v -> I:m
    1:v -> R:drag      effort = cd*f*abs(f)
    1:v -> C:spring    effort = k*q + k3*q**3
""")
sys = bg.state_equations()
print(sys)
print(sys.linearize())
print(sys.linearize(x0={"p_m": 2.0, "q_spring": 0.5}))
