"""Mughal §6.1, an algebraic loop: resistors whose causality depends on each other.

Se -> 1{R1} -> 0{R2} -> 1{R3, C}. After the source and the capacitor, the three resistors are
left; choosing R1's causality arbitrarily closes a loop R1-R2-R3 that the structural engine
finds and solves. By hand (node voltage e_b across R2, with the C branch current
i = (e_b - q/C)/R3): dq/dt = (R2*E - (R1 + R2)*q/C) / (R1*R2 + R1*R3 + R2*R3).
"""

import bondsim as bs

bg = bs.BondGraph.from_text("""
    Se:E -> 1:a
    1:a -> R:R1
    1:a -> 0:b
    0:b -> R:R2
    0:b -> 1:c
    1:c -> R:R3
    1:c -> C:C
""")
report = bg.assign_causality()
print("algebraic loops:", report.algebraic_loops)
print(bg.state_equations())
