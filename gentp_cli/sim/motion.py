"""Arm motion with ManiSkill's ``pd_ee_pose`` controller: straight Cartesian segments in small
increments, IK checks before moving (an unreachable target would otherwise fail silently), and
the gripper. Positions are world coordinates; orientations are world rotation matrices.
"""

from __future__ import annotations

import numpy as np
import torch
from mani_skill.utils.geometry.rotation_conversions import matrix_to_euler_angles
from mani_skill.utils.structs.pose import Pose
from transforms3d.quaternions import mat2quat, quat2mat

STEP_M = 0.03            # Cartesian step per control step (20 Hz)
SLOW_STEP_M = 0.012      # Cartesian step of a final approach (contact)
STEP_RAD = 0.15          # rotation step per control step
POS_TOL = 0.012          # reached when closer than this (m)
HOLD_STEPS = 25          # extra control steps allowed to converge
OPEN, CLOSED = 1.0, -1.0
#: TCP orientation pointing straight down (gripper z along world -z), yaw 0.
R_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_axis(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues rotation about a unit ``axis``."""
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def down(yaw: float) -> np.ndarray:
    """Top-down grasp orientation with the fingers closing along +-(-sin yaw, cos yaw)."""
    return rot_z(yaw) @ R_DOWN


def yaw_of(R: np.ndarray) -> float:
    """Yaw of a (roughly) top-down TCP rotation: the angle of its x axis in the xy plane."""
    return float(np.arctan2(R[1, 0], R[0, 0]))


def nearest_yaw(yaw: float, R_now: np.ndarray) -> float:
    """``yaw`` or ``yaw + pi`` (the same for a parallel gripper), whichever turns the wrist less."""
    now = yaw_of(R_now)
    return min((yaw, yaw + np.pi, yaw - np.pi), key=lambda y: abs(np.angle(np.exp(1j * (y - now)))))


def tcp(env) -> tuple[np.ndarray, np.ndarray]:
    """Current TCP position (3,) and rotation (3, 3), world frame."""
    pose = env.agent.tcp.pose
    return pose.p[0].cpu().numpy().astype(float), quat2mat(pose.q[0].cpu().numpy().astype(float))


def _base_pose(env, p: np.ndarray, R: np.ndarray) -> Pose:
    world = Pose.create_from_pq(torch.from_numpy(np.asarray(p, dtype=np.float32)[None]),
                                torch.from_numpy(np.asarray(mat2quat(R), dtype=np.float32)[None]))
    return env.agent.robot.pose.inv() * world


def ik(env, p: np.ndarray, R: np.ndarray) -> torch.Tensor | None:
    """Arm joint angles (1, 7) for TCP pose (p, R) from the current ones, or None."""
    ctrl = env.agent.controller.controllers["arm"]
    return ctrl.kinematics.compute_ik(_base_pose(env, p, R), env.agent.robot.get_qpos())


def reachable(env, p: np.ndarray, R: np.ndarray) -> bool:
    """Whether IK finds joint angles for TCP pose (p, R)."""
    return ik(env, p, R) is not None


def _action(env, p: np.ndarray, R: np.ndarray, grip: float) -> torch.Tensor:
    bp = _base_pose(env, p, R)
    euler = matrix_to_euler_angles(torch.tensor(quat2mat(bp.q[0].numpy()), dtype=torch.float32), "XYZ")
    return torch.cat([bp.p[0], euler, torch.tensor([grip])])


def hold_action(env) -> torch.Tensor:
    """The action that keeps the TCP where it is, gripper open."""
    p, R = tcp(env)
    return _action(env, p, R, OPEN)


def _slerp(R0: np.ndarray, R1: np.ndarray, t: float) -> np.ndarray:
    q0, q1 = mat2quat(R0), mat2quat(R1)
    if np.dot(q0, q1) < 0:
        q1 = -q1
    d = float(np.clip(np.dot(q0, q1), -1.0, 1.0))
    th = np.arccos(d)
    q = q0 if th < 1e-6 else (np.sin((1 - t) * th) * q0 + np.sin(t * th) * q1) / np.sin(th)
    return quat2mat(q / np.linalg.norm(q))


def _angle(R0: np.ndarray, R1: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(R0.T @ R1) - 1) / 2, -1.0, 1.0)))


class Mover:
    """Moves one env's arm and counts control steps."""

    def __init__(self, env):
        self.env = env
        self.steps = 0
        self.grip = OPEN

    def step(self, p: np.ndarray, R: np.ndarray) -> None:
        self.env._step_action(_action(self.env, p, R, self.grip))
        self.steps += 1

    def move(self, p, R, tol: float = POS_TOL, step: float = STEP_M, rot_step: float = STEP_RAD) -> bool:
        """Straight line to (p, R) in increments of ``step`` metres; True when the TCP got
        within ``tol``."""
        p = np.asarray(p, dtype=float)
        p0, R0 = tcp(self.env)
        n = int(max(np.ceil(np.linalg.norm(p - p0) / step), np.ceil(_angle(R0, R) / rot_step), 1))
        for i in range(1, n + 1):
            self.step(p0 + (p - p0) * i / n, _slerp(R0, R, i / n))
        for _ in range(HOLD_STEPS):
            if np.linalg.norm(tcp(self.env)[0] - p) < tol:
                return True
            self.step(p, R)
        return bool(np.linalg.norm(tcp(self.env)[0] - p) < tol)

    def path(self, waypoints: list[tuple[np.ndarray, np.ndarray]], tol: float = POS_TOL) -> bool:
        """Visit waypoints in order (the last one slowly); stops at the first one not reached."""
        n = len(waypoints)
        return all(self.move(p, R, tol, step=SLOW_STEP_M if i == n - 1 else STEP_M)
                   for i, (p, R) in enumerate(waypoints))

    def gripper(self, value: float, steps: int = 8) -> None:
        """Open (+1) or close (-1) the gripper in place."""
        self.grip = value
        p, R = tcp(self.env)
        for _ in range(steps):
            self.step(p, R)



REHOME_STEPS = 40        # physics steps (100 Hz) to settle into the home posture


def rehome(env, steps: int = REHOME_STEPS) -> None:
    """Drive the arm joints to the env's canonical home configuration (gripper unchanged).

    The TCP is already at (or near) the home position; this removes the drift of the redundant
    joints and of the wrist yaw that step-by-step IK accumulates over many skills.
    """
    arm = env.agent.controller.controllers["arm"]
    arm.set_drive_targets(env._home_qpos()[:, : len(arm.joints)])
    env.settle(steps)
