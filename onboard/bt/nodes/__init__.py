"""The leaf nodes the trees may use, by BehaviorTree.CPP registration ID (docs/design.md §5)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from onboard.bt.loader import LeafFactory
from onboard.bt.nodes import actions, conditions
from onboard.bt.nodes.base import AsyncAction, ConditionNode

if TYPE_CHECKING:
    from onboard.context import AgentContext

CONDITIONS = [
    conditions.MissionOver, conditions.Idle, conditions.IsBatteryEnough, conditions.IsBatteryFull,
    conditions.IsTaskMonitor, conditions.IsTaskInspect, conditions.IsTaskDeliverTool, conditions.IsTaskRecharge,
    conditions.IsNearWP, conditions.IsNearHuman, conditions.IsNearToolStation, conditions.IsNearChargingPad,
    conditions.HasTool, conditions.NeedToDropTool,
]
ACTIONS = [
    actions.GoNearWP, actions.GoNearHuman, actions.GoNearToolStation, actions.GoNearChargingPad,
    actions.TakeImage, actions.MonitorHumanTarget, actions.PickTool, actions.DropTool, actions.DeliverTool,
    actions.Recharge, actions.BackToStation,
]
NODE_CLASSES: dict[str, type[ConditionNode] | type[AsyncAction]] = {c.__name__: c for c in CONDITIONS + ACTIONS}


def registry(ctx: AgentContext) -> dict[str, tuple[str, LeafFactory]]:
    """ID → (kind, factory) for onboard.bt.loader.load_tree, every node bound to `ctx`."""
    return {node_id: (cls.KIND, _factory(cls, ctx)) for node_id, cls in NODE_CLASSES.items()}


def _factory(cls: type[ConditionNode] | type[AsyncAction], ctx: AgentContext) -> LeafFactory:
    """Builds `cls` leaves bound to `ctx` (a function per class: each closes over its own)."""

    def make(name: str, attrs: Mapping[str, str]) -> ConditionNode | AsyncAction:
        return cls(name, ctx, attrs)

    return make
