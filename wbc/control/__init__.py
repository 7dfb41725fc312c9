"""Combining tasks into a torque: the task contract, the controller, priority levels and diagnostics."""
