"""The dashboard's widgets, one per module."""

from console.dashboard.widgets.bt_view import BTView
from console.dashboard.widgets.event_log import EventLog
from console.dashboard.widgets.fleet_table import FleetTable
from console.dashboard.widgets.gcs_status import GcsStatus
from console.dashboard.widgets.tasks_table import TasksTable
from console.dashboard.widgets.timeline import Timeline
from console.dashboard.widgets.world_map import WorldMap

__all__ = ["BTView", "EventLog", "FleetTable", "GcsStatus", "TasksTable", "Timeline", "WorldMap"]
