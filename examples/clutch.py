"""A friction clutch that slips, locks and slips again: a hybrid model with three modes.

Two inertias J1 (driven by the torque tau) and J2 (a load torque) are coupled by a dry-friction
clutch pressed with the normal force Fn. Slipping, it transmits mu_k*Fn in the direction of the
relative speed; stuck, the two are one body and the transmitted torque follows from the
equations until it exceeds mu_s*Fn. Each mode is an EquationModel System (4 states slipping, 3
stuck: the engine eliminates w2 = w1); the modes switch on zero crossings.

The run starts slipping with the driven side fast and a small torque: the plates lock at
t = w10 / (a2 - a1); from t = 1 the torque ramps up, and the clutch breaks loose when the torque
it must transmit reaches mu_s*Fn.
"""

import numpy as np

import bondsim as bs

BODIES = """
    J1*der(w1) = tau - tau_c
    J2*der(w2) = tau_c - load
    der(phi1) = w1
    der(phi2) = w2
"""
PARAMS = {"J1": 0.5, "J2": 1.5, "mu_k": 0.3, "mu_s": 0.4, "Fn": 100.0}


def clutch() -> bs.HybridSystem:
    slip = bs.EquationModel(BODIES + "tau_c = s*mu_k*Fn", variables=["tau_c"],
                            inputs=["tau", "load"], outputs={"tau_c": "tau_c"}).system()
    stick = bs.EquationModel(BODIES + "w2 = w1", variables=["tau_c"], inputs=["tau", "load"],
                             outputs={"tau_c": "tau_c"}).system()
    lock = {"w1": "(J1*w1 + J2*w2)/(J1 + J2)"}
    holds = "abs(tau_c) <= mu_s*Fn"
    return bs.HybridSystem(
        [bs.HybridMode("slip+", slip, {"s": 1}), bs.HybridMode("slip-", slip, {"s": -1}),
         bs.HybridMode("stick", stick)],
        [bs.Transition("slip+", "stick", "w1 - w2", -1, reset=lock, when=holds, name="lock"),
         bs.Transition("slip+", "slip-", "w1 - w2", -1, name="reverse"),
         bs.Transition("slip-", "stick", "w1 - w2", +1, reset=lock, when=holds, name="lock"),
         bs.Transition("slip-", "slip+", "w1 - w2", +1, name="reverse"),
         bs.Transition("stick", "slip+", "tau_c - mu_s*Fn", +1, name="break loose"),
         bs.Transition("stick", "slip-", "tau_c + mu_s*Fn", -1, name="break loose")],
        name="clutch")


def main() -> None:
    res = clutch().simulate(np.linspace(0, 4, 401), "slip+", x0={"w1": 20.0},
                            inputs={"tau": "10 + ramp(20, t0=1)", "load": 5.0},
                            params=PARAMS)
    print("Mode history")
    print(res)
    print()
    for t, label, source, target in res.transitions:
        print(f"t = {t:.6f} s  {label}: {source} -> {target}")
    J1, J2, muk, mus, Fn = (PARAMS[k] for k in ("J1", "J2", "mu_k", "mu_s", "Fn"))
    a1, a2 = (10 - muk * Fn) / J1, (muk * Fn - 5) / J2
    t_slip = 1 + (((J1 + J2) * mus * Fn - J1 * 5) / J2 - 10) / 20
    print(f"closed form: lock at {20 / (a2 - a1):.6f} s, break loose at {t_slip:.6f} s")
    print(f"speeds at the end: w1 = {res['w1'][-1]:.3f} rad/s, w2 = {res['w2'][-1]:.3f} rad/s")


if __name__ == "__main__":
    main()
