"""Mughal Ex. 5.6/5.8: a mass-spring-damper driven by a force F.

The bond graph is one 1-junction (the common velocity) with the mass, the damper and the spring
on it. Expected: states [p_m, q_k], A = [[-b/m, -k], [1/m, 0]], B = [[1], [0]], and for the
spring force as output C = [[0, k]], D = [[0]].
"""

import bondsim as bs

bg = bs.BondGraph.from_text("""
    Se:F -> 1:v
    1:v -> I:m
    1:v -> R:b
    1:v -> C:k      compliance = 1/k
""")
print(bg.assign_causality())
sys = bg.state_equations(outputs={"Fk": "e(k)"})
print(sys)
lin = sys.linearize()
print(lin)
A, B, C, D = lin.numeric({"m": 1.0, "b": 0.4, "k": 4.0})
print("numeric A =", A.tolist())
