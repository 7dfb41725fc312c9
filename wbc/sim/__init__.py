"""Simulation: the simulator, the paper's scenarios and their figures."""
