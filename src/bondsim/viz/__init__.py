"""Drawing: bond graphs and response, Bode and pole-zero plots (matplotlib, imported lazily)."""
