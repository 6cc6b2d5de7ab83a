"""Load a robot preset (and a custom robot), then forward and inverse kinematics on numpy arrays.

    python examples/python/robot_kinematics.py

Joint values are radians in the paper's Table-I convention; poses are 4x4 TCP transforms (m).
"""

import numpy as np

import wristpass as wp

print("presets:", ", ".join(wp.robots()))
robot = wp.Robot("comau-smart-six")
print(robot, "L1..L5 =", robot.lengths, "m")

# FK of the paper's Fig. 10 singular pose (q5 = 0), then every IK solution of that pose.
q_sing = np.array([0.0, -np.pi / 4, 0.0, 0.0, 0.0, 0.0])
T = robot.fk(q_sing)
print("TCP position", T[:3, 3], "m")
solutions = robot.ik(T)
print(f"{len(solutions)} IK solutions; inside the joint limits: {len(robot.ik(T, within_limits=True))}")

# A straight line of 1000 poses through the singular point, solved with branch continuity (each pose near
# the previous solution), as a controller would: no jump of q4/q6 although q5 crosses 0.
line = np.repeat(T[None], 1000, axis=0)
line[:, 1, 3] += np.linspace(-0.29, 0.29, 1000)
q = robot.ik(line, near=q_sing, chain=True)
print("largest joint step along the line (rad):", np.abs(np.diff(q, axis=0)).max(axis=0).round(3))

# A custom robot in the trajectory files' [robot] schema.
custom = wp.Robot.from_toml(
    """
    [robot]
    l1 = 0.20
    l2 = 0.70
    l3 = 0.10
    l4 = 0.75
    l5 = 0.10
    lower_limits_deg = [-170.0, -175.0, -90.0, -210.0, -130.0, -360.0]
    upper_limits_deg = [170.0, 65.0, 80.0, 210.0, 130.0, 360.0]
    tool = { position = [0.0, 0.0, 0.12] }
    """
)
print(custom, "TCP at q = 0:", custom.fk(np.zeros(6))[:3, 3], "m")
