"""A modulated transformer: a torque drives an arm of length l on a torsion spring; the arm's
tip moves with velocity l*cos(theta)*omega against a linear damper b.

MTF:arm modulus = l*cos(q_theta), with q_theta the twist of the spring, so the damping torque
is b*l**2*cos(q_theta)**2*omega: dp_J/dt = T - kt*q_theta - b*l**2*cos(q_theta)**2*p_J/J.
"""

import bondsim as bs

bg = bs.BondGraph.from_text("""
    Se:T -> 1:w
    1:w -> I:J
    1:w -> C:theta       compliance = 1/kt
    1:w -> MTF:arm       modulus = l*cos(q_theta)
    MTF:arm -> 1:tip
    1:tip -> R:b
""")
sys = bg.state_equations()
print(sys)
print(sys.linearize())
