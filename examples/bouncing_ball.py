"""A ball dropped from 1 m, bouncing with a coefficient of restitution of 0.8.

Gravity is an effort source on the ball's momentum; the height is a displacement sensor on the
velocity junction. Each impact is an event (height crossing zero downwards) that resets the
momentum to -0.8 times its value. Impacts come at sqrt(2h/g) = 0.4515 s, then every
2*0.8**k*sqrt(2h/g) later.
"""

import bondsim as bs

ball = bs.BondGraph.from_text("""
    Se:weight -> 1:v     effort = -m*g
    1:v -> I:m
    1:v -> Dq:h
""").state_equations()
impact = bs.Event("q_h", direction=-1, reset={"p_m": "-0.8*p_m"}, name="impact")
res = ball.simulate(3, x0={"q_h": 1.0}, params={"m": 0.1, "g": 9.81}, events=[impact],
                    rtol=1e-9, atol=1e-12)
for name, time, state in res.events[:4]:
    print(f"{name} at t = {time:.4f} s, momentum {state[0]:+.4f} kg m/s")
print(res.stats)
