"""Mughal §6.2, derivative causality: two capacitors on one 0-junction behind a resistor.

Se -> 1{R} -> 0{C1, C2}. C2 gets derivative causality; one state remains,
dq_C1/dt = C1/(C1 + C2)*(Se - q_C1/C1)/R, with q_C2 = (C2/C1)*q_C1: the pair acts as a single
capacitor C1 + C2.
"""

import bondsim as bs

bg = bs.BondGraph.from_text("""
    Se:Se -> 1:a
    1:a -> R:R
    1:a -> 0:b
    0:b -> C:C1
    0:b -> C:C2
""")
report = bg.assign_causality()
print(report)
sys = bg.state_equations()
print(sys)
print("dependent:", sys.dependent)
print(bg.equations())
