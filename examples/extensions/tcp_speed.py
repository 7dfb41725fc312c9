"""A velocity-QP constraint: a TCP's speed along each world axis at most v_max (docs/extending.md)."""

from wbc.qp.constraints import Constraint


class TcpSpeed(Constraint):
    """|J_lin v|_i <= v_max (m/s) for the frame's linear velocity, three hard rows over x = (v, slacks)."""

    rows = 3

    def __init__(self, frame: str, v_max: float = 0.1):
        self.frame, self.v_max, self.name = frame, v_max, f"speed_{frame}"

    def fill(self, state, ctx, G, l, u):
        G[:] = 0.0
        G[:, : ctx.nv] = state.frame(self.frame).J[:3]
        l[:], u[:] = -self.v_max, self.v_max
