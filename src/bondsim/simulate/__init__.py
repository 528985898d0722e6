"""Simulation: compile a System's equations and integrate them in time, with input signals."""
