"""The torque QP of mode "qp": problem, constraints and solvers."""

from .problem import QPInfo, QPSettings, TorqueQP, available_solvers

__all__ = ["QPInfo", "QPSettings", "TorqueQP", "available_solvers"]
