"""Condition nodes (thesis §4.3): instant checks of the blackboard and telemetry."""

from __future__ import annotations

import math

from acw.geometry import horizontal_distance
from acw.tasks import TaskType
from onboard.bt.nodes.base import ConditionNode


class MissionOver(ConditionNode):
    def check(self) -> bool:
        return self.ctx.mission_over


class Idle(ConditionNode):
    """No task queued (the emergency protocol empties the queue to make the ACW idle)."""

    def check(self) -> bool:
        return not self.ctx.queue


class IsBatteryEnough(ConditionNode):
    """The flag the main loop's battery check keeps (§4.3.1); the node only reads it."""

    def check(self) -> bool:
        return self.ctx.battery_enough


class IsBatteryFull(ConditionNode):
    """Full and resting on the ground: an idle ACW in the air still goes to its pad. Pads
    shared in time: resting on the ground off every pad, whatever the charge
    (AgentContext.resting)."""

    def check(self) -> bool:
        return self.ctx.resting()


class _IsTask(ConditionNode):
    TYPE: TaskType

    def check(self) -> bool:
        return self.ctx.head_is(self.TYPE)


class IsTaskMonitor(_IsTask):
    TYPE = TaskType.MONITOR


class IsTaskInspect(_IsTask):
    TYPE = TaskType.INSPECT


class IsTaskDeliverTool(_IsTask):
    TYPE = TaskType.DELIVER


class IsTaskRecharge(_IsTask):
    TYPE = TaskType.RECHARGE


class IsNearWP(ConditionNode):
    """Within near_waypoint (2 m) of the next waypoint to image."""

    def check(self) -> bool:
        wp, pos = self.ctx.next_waypoint(), self.ctx.position
        return wp is not None and pos is not None and math.dist(wp, pos) <= self.ctx.planner.thresholds.near_waypoint


class IsNearHuman(ConditionNode):
    """Within the monitoring (or hand-over) distance + near_human_extra (1 m) of the human."""

    def check(self) -> bool:
        return self.ctx.is_near_human()


class IsNearToolStation(ConditionNode):
    def check(self) -> bool:
        p, pos = self.ctx.tool_station_point(), self.ctx.position
        return p is not None and pos is not None and math.dist(p, pos) <= self.ctx.planner.thresholds.near_waypoint


class IsNearChargingPad(ConditionNode):
    """Over the pad within near_pad (0.5 m) horizontally; landed within its charging area
    (pad_radius, 1 m). While Recharge lands on this pad the condition holds: a real autopilot
    drifts during the descent, and judging it there would halt the landing and climb back up —
    Recharge judges where the vehicle touches down instead, and that judgement stands until
    the vehicle takes off again."""

    def check(self) -> bool:
        ctx = self.ctx
        pos = ctx.position
        if pos is None:
            return False
        name, pad = ctx.charging_pad()
        if ctx.pad_landing == name:
            return True
        if ctx.leaves_pad():
            return False  # idle and full on a shared pad: not its pad any more (GoNearChargingPad parks it)
        if ctx.standing_on() == name:
            return True  # judged at touch-down; the grounded estimate drifts, the vehicle does not
        t = ctx.planner.thresholds
        return horizontal_distance(pos, pad) <= (t.near_pad if ctx.autopilot.in_air else t.pad_radius)


class HasTool(ConditionNode):
    """Holds the tool the delivery at the head of the queue needs."""

    def check(self) -> bool:
        h = self.ctx.head()
        return h is not None and h.type is TaskType.DELIVER and self.ctx.held_tool == h.task.tool


class NeedToDropTool(ConditionNode):
    def check(self) -> bool:
        return self.ctx.needs_tool_drop()
