"""A DC motor: armature (Ra, La), torque constant Km (a gyrator), rotor J1 with friction b, a
load torque TL, and a gear TF:n to a second inertia J2 rigidly coupled to the rotor.

J2 is in derivative causality; the reduced model has the reflected inertia J1 + n**2*J2 (with
e1 = n*e2, f2 = n*f1 the load turns n times as fast as the rotor).
"""

import bondsim as bs

motor = """
    Se:V -> 1:i
    1:i -> R:Ra
    1:i -> I:La
    1:i -> GY:Km
    GY:Km -> 1:w
    1:w -> I:J1
    1:w -> R:b
    Se:TL -> 1:w
"""
sys = bs.BondGraph.from_text(motor).state_equations(outputs={"speed": "f(J1)"})
print(sys)
print(sys.linearize())

geared = bs.BondGraph.from_text(motor + """
    1:w -> TF:n
    TF:n -> 1:load
    1:load -> I:J2
""")
print(geared.assign_causality())
print(geared.state_equations())
