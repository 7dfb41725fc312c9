"""The robot model: Robot (pinocchio model, coupling, arms, neutral posture), the skeleton and robot specs."""
