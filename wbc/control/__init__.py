"""Combining tasks into a torque: the controller, priority levels and diagnostics."""
