"""A stiff circuit: two RC sections with time constants 1e-4 s and 1 s.

Explicit RK45 is held to tiny steps by the fast mode long after it has died out; BDF and
CVODE (implicit, with the generated analytic Jacobian) take far fewer. The energy audit checks
stored energy against source power minus resistor losses.
"""

import numpy as np

import bondsim as bs

circuit = bs.BondGraph.from_text("""
    Se:E -> 1:a
    1:a -> R:R1
    1:a -> 0:n
    0:n -> C:C1
    0:n -> 1:b
    1:b -> R:R2
    1:b -> C:C2
""")
sys = circuit.state_equations()
params = {"R1": 1.0, "C1": 1e-4, "R2": 1.0, "C2": 1.0}
for method in ("RK45", "BDF", "CVODE"):
    res = sys.simulate(5, inputs={"E": "step(1)"}, params=params, method=method)
    print(f"{method:6s} q_C2(5) = {res['q_C2'][-1]:.6f}  {res.stats}")
# the audit integrates the powers over the output times: sample the fast transient finely
times = np.concatenate([np.linspace(0, 1e-3, 501), np.linspace(1e-3, 5, 1001)[1:]])
res = sys.simulate(times, inputs={"E": 1.0}, params=params, method="BDF", rtol=1e-10,
                   atol=1e-12)
print("energy balance, relative residual:", res.energy_balance().relative_residual)
