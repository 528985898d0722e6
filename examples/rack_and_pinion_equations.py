"""A rack and pinion written as acausal equations (no causality chosen by hand).

The rolling condition x = r*theta is a constraint among states (a structural singularity):
the engine differentiates it, makes x and v dependent, and ends with order 2, apparent
inertia J2 + m*r**2, friction B1 + B3*r**2 and stiffness k2*r**2.
"""

import bondsim as bs

model = bs.EquationModel("""
    J2*der(w) = T - r*Fc - B1*w
    m*der(v) = Fc - B3*v - k2*x
    der(theta) = w
    der(x) = v
    x = r*theta
""", variables=["Fc"], inputs=["T"])
sorting = model.sorting()
print(sorting)
print(sorting.system)
