"""A crane crab (gantry crane) written as its raw, cut-open equations.

The cart m_c is pulled by a rope on drum 1 (J1, r1, torque tau1); the load m_l hangs on a
rope of length l paid out by drum 2 (J2, r2, torque tau2), swinging by theta. The engine
finds the algebraic loop over the accelerations and the rope tensions, solves it, and ends
with order 6. The torque tau2 = -r2*m_l*g holds the load; here a little more hoists it
while drum 1 accelerates the cart and the load swings back.
"""

import numpy as np

import bondsim as bs

model = bs.EquationModel("""
    J1*alpha1 = tau1 - r1*F1                  # drum 1 winds the cart rope
    r1*alpha1 = der(v)                        # the cart rope rolls on drum 1
    m_c*der(v) = F1 + F2*sin(theta)           # cart
    J2*alpha2 = tau2 + r2*F2                  # drum 2 pays out the hoist rope
    r2*alpha2 = der(w)
    m_l*(der(v)*sin(theta) + der(w) - l*omega**2) = m_l*g*cos(theta) - F2
    m_l*(der(v)*cos(theta) + l*der(omega) + 2*w*omega) = -m_l*g*sin(theta)
    der(x) = v
    der(l) = w
    der(theta) = omega
""", variables=["F1", "F2", "alpha1", "alpha2"], inputs=["tau1", "tau2"])
sorting = model.sorting()
print(sorting)

params = {"m_c": 5.0, "m_l": 2.0, "J1": 0.04, "J2": 0.03, "r1": 0.1, "r2": 0.08, "g": 9.81}
hold = params["r2"] * params["m_l"] * params["g"]
res = sorting.system.simulate(np.linspace(0, 3, 7), x0={"l": 1.0}, params=params,
                              inputs={"tau1": 0.2, "tau2": -1.05 * hold})
for t, x, l, theta in zip(res.t, res["x"], res["l"], res["theta"]):
    print(f"t = {t:3.1f} s   x = {x:6.3f} m   l = {l:5.3f} m   theta = {theta:6.3f} rad")
