"""Mughal Ex. 5.6(a): a source feeding C in series, R1 in parallel, then R2 and I in series.

Se -> 1{C} -> 0{R1} -> 1{R2, I}. Expected for states [q_C, p_I]:
A = [[-1/(R1*C), 1/I], [-1/C, -R2/I]], B = [[1/R1], [1]].
"""

import bondsim as bs

bg = bs.BondGraph.from_text("""
    Se:E -> 1:a
    1:a -> C:C
    1:a -> 0:b
    0:b -> R:R1
    0:b -> 1:c
    1:c -> R:R2
    1:c -> I:I
""")
sys = bg.state_equations()
print(sys)
print(sys.linearize())
