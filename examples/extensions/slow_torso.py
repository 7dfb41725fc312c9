"""A torque-QP constraint: bounded torso accelerations, relaxed by a slack of its own (docs/extending.md)."""

from wbc.qp.constraints import Constraint


class SlowTorso(Constraint):
    """|qdd_j| <= a_max (rad/s^2) on the torso joints, as two rows per joint over y = (qdd, slacks):
    qdd_j + s >= -a_max and -qdd_j + s >= -a_max. The one slack s >= 0 this constraint owns
    relaxes both and no other constraint's rows; it costs slack_weight / 2 s^2 in the QP."""

    name, slacks, slack_weight = "slow_torso", 1, 1e3

    def __init__(self, robot, a_max: float = 2.0, joints=("torso_1", "torso_2", "torso_3")):
        self.joints = [robot.joint_index(j) for j in joints]
        self.rows, self.a_max = 2 * len(self.joints), a_max

    def fill(self, state, ctx, G, l, u):
        G[:] = 0.0
        for r, j in enumerate(self.joints):
            G[2 * r, j], G[2 * r, ctx.slack] = 1.0, 1.0      # qdd_j + s >= -a_max
            G[2 * r + 1, j], G[2 * r + 1, ctx.slack] = -1.0, 1.0  # -qdd_j + s >= -a_max
        l[:], u[:] = -self.a_max, float("inf")
