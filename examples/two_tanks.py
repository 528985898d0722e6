"""Two tanks joined by an orifice, filled by a pump: Q -> tank1 -> orifice -> tank2 -> drain.

The orifice is a nonlinear resistor R:valve flow = Cd*sign(e)*sqrt(abs(e)) between the two
pressures (e = q/C of each tank); the drain a linear resistor.
"""

import bondsim as bs

bg = bs.BondGraph.from_text("""
    Sf:Q -> 0:p1
    0:p1 -> C:tank1
    0:p1 -> 1:dp
    1:dp -> R:valve    flow = Cd*sign(e)*sqrt(abs(e))
    1:dp -> 0:p2
    0:p2 -> C:tank2
    0:p2 -> R:drain
    0:p1 -> De:pressure1
""")
sys = bg.state_equations()
print(sys)
