import matplotlib
import pytest

matplotlib.use("Agg")


@pytest.fixture
def rc():
    """Se:E -> 1{R1, C1}: q(t) = C1*E*(1 - exp(-t/(R1*C1))) from rest."""
    import bondsim as bs

    return bs.BondGraph.from_text("Se:E -> 1:a\n1:a -> R:R1\n1:a -> C:C1").state_equations(
        outputs={"i": "f(R1)"}
    )
