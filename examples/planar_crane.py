"""A crane crab from planar-mechanics components: no equation written by hand.

The cart runs on a rail (a prismatic joint) pulled by the rope of drum 1; the load hangs from
a hinge at the cart on a rope (a prismatic joint along the rope) paid out by drum 2. Each
drum is a rotational inertia turned by a motor torque, coupled to its rope by a rack and
pinion of the drum's radius. The engine eliminates the bodies' absolute coordinates and the
drum angles: the states are the cart position, the swing angle, the paid-out rope and their
rates. The hoist motor holding -r2*m_l*g keeps the load at rest; with the cart drive off and
a lighter hoist torque the load swings and sinks, and the energy audit balances.
"""

import numpy as np

from bondsim.components import ComponentModel
from bondsim.components.library import rotational as rot
from bondsim.components.library import translational as tr
from bondsim.components.planar import Body, Fixed, FixedTranslation, Prismatic, Revolute, World

PARAMS = {"m_c": 5.0, "m_l": 2.0, "J1": 0.04, "J2": 0.03, "r1": 0.1, "r2": 0.08, "l0": 0.5,
          "g": 9.81}


def crane() -> ComponentModel:
    m = ComponentModel("crane")
    world, ground = m.add(World("world", g="g"), Fixed("ground"))
    rail, cart = m.add(Prismatic("rail", use_flange=True, rx="1", ry="0"),
                       Body("cart", m="m_c", I="0"))
    rope1, drum1, motor1 = m.add(tr.RackAndPinion("rope1", r="r1"),
                                 rot.Inertia("drum1", J="J1"), rot.Torque("tau1"))
    swing, hoist, hook, load = m.add(Revolute("swing"),
                                     Prismatic("hoist", use_flange=True, rx="0", ry="-1"),
                                     FixedTranslation("hook", rx="0", ry="-l0"),
                                     Body("load", m="m_l", I="0"))
    rope2, drum2, motor2 = m.add(tr.RackAndPinion("rope2", r="r2"),
                                 rot.Inertia("drum2", J="J2"), rot.Torque("tau2"))
    for a, b in [(ground.frame, rail.frame_a), (rail.frame_b, cart.frame_a),
                 (rail.flange_a, rope1.flange_t), (rope1.flange_r, drum1.flange_a),
                 (motor1.flange, drum1.flange_b),
                 (cart.frame_a, swing.frame_a), (swing.frame_b, hoist.frame_a),
                 (hoist.frame_b, hook.frame_a), (hook.frame_b, load.frame_a),
                 (hoist.flange_a, rope2.flange_t), (rope2.flange_r, drum2.flange_a),
                 (motor2.flange, drum2.flange_b)]:
        m.connect(a, b)
    return m


if __name__ == "__main__":
    system = crane().system()
    print(f"order {len(system.states)}: states {', '.join(s.name for s in system.states)}")
    holding = -PARAMS["r2"] * PARAMS["m_l"] * PARAMS["g"]
    res = system.simulate(np.linspace(0, 1, 101), params=PARAMS,
                          inputs={"tau1": 0.0, "tau2": holding}, rtol=1e-10, atol=1e-12)
    print(f"holding torque {holding:.4f} N m: rope paid out "
          f"{res['hoist_s'][-1] - res['hoist_s'][0]:.2e} m in 1 s")
    res = system.simulate(np.linspace(0, 3, 3001), x0={"swing_phi": 0.4, "rail_v": 0.3},
                          params=PARAMS, inputs={"tau1": 0.0, "tau2": 0.9 * holding},
                          rtol=1e-11, atol=1e-12)
    balance = res.energy_balance()
    print(f"swing {np.ptp(res['swing_phi']):.3f} rad peak to peak, rope paid out "
          f"{res['hoist_s'][-1]:.3f} m in 3 s")
    print(f"hoist work {balance.supplied[-1]:.4f} J, stored energy change "
          f"{balance.stored[-1] - balance.stored[0]:.4f} J, relative residual "
          f"{balance.relative_residual:.1e}")
