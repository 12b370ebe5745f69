"""Multirotor point mass: velocity-limited, acceleration-limited motion toward a target.

One function per axis group (horizontal, vertical) so the limits of PX4's MPC_* parameters
map one to one. The braking profile v = sqrt(2 a d) stops on the target without
overshooting; pure functions of (state, target, dt).
"""

from __future__ import annotations

import math


def _approach(p: float, v: float, target: float, dt: float, vmax_pos: float, vmax_neg: float, acc: float) -> tuple[float, float]:
    d = target - p
    dist = abs(d)
    vmax = vmax_pos if d > 0 else vmax_neg
    v_des = math.copysign(min(vmax, math.sqrt(2.0 * acc * dist)), d) if dist > 1e-9 else 0.0
    dv = max(-acc * dt, min(acc * dt, v_des - v))
    v += dv
    step = v * dt
    if dist <= 1e-9 or (abs(step) >= dist and step * d > 0):
        return target, 0.0  # arrives this step
    return p + step, v


def approach_xy(
    pos: tuple[float, float], vel: tuple[float, float], target: tuple[float, float], dt: float, vmax: float, acc: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Move (x, y) toward target along the straight line, within speed and acceleration limits."""
    dx, dy = target[0] - pos[0], target[1] - pos[1]
    dist = math.hypot(dx, dy)
    if dist <= 1e-9 and math.hypot(*vel) < 1e-9:
        return target, (0.0, 0.0)
    speed = min(vmax, math.sqrt(2.0 * acc * dist))
    vdx, vdy = (dx / dist * speed, dy / dist * speed) if dist > 1e-9 else (0.0, 0.0)
    return _accelerate(pos, vel, (vdx, vdy), dt, acc, target=target, dist=dist)


def velocity_xy(
    pos: tuple[float, float], vel: tuple[float, float], v_des: tuple[float, float], dt: float, vmax: float, acc: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Follow a horizontal velocity setpoint (offboard), within the limits."""
    s = math.hypot(*v_des)
    if s > vmax:
        v_des = (v_des[0] / s * vmax, v_des[1] / s * vmax)
    return _accelerate(pos, vel, v_des, dt, acc)


def _accelerate(pos, vel, v_des, dt, acc, target=None, dist=0.0):
    ax, ay = v_des[0] - vel[0], v_des[1] - vel[1]
    a = math.hypot(ax, ay)
    if a > acc * dt:
        ax, ay = ax / a * acc * dt, ay / a * acc * dt
    vx, vy = vel[0] + ax, vel[1] + ay
    sx, sy = vx * dt, vy * dt
    if target is not None and math.hypot(sx, sy) >= dist:
        return target, (0.0, 0.0)
    return (pos[0] + sx, pos[1] + sy), (vx, vy)


def approach_z(z: float, vz: float, target: float, dt: float, v_up: float, v_down: float, acc: float) -> tuple[float, float]:
    """Climb or descend toward target altitude, within the limits."""
    return _approach(z, vz, target, dt, v_up, v_down, acc)


def velocity_z(z: float, vz: float, vz_des: float, dt: float, v_up: float, v_down: float, acc: float) -> tuple[float, float]:
    vz_des = max(-v_down, min(v_up, vz_des))
    dv = max(-acc * dt, min(acc * dt, vz_des - vz))
    vz += dv
    return z + vz * dt, vz
