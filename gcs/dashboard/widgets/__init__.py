"""The dashboard's widgets, one per module."""

from gcs.dashboard.widgets.bt_view import BTView
from gcs.dashboard.widgets.event_log import EventLog
from gcs.dashboard.widgets.fleet_table import FleetTable
from gcs.dashboard.widgets.gcs_status import GcsStatus
from gcs.dashboard.widgets.tasks_table import TasksTable
from gcs.dashboard.widgets.timeline import Timeline
from gcs.dashboard.widgets.world_map import WorldMap

__all__ = ["BTView", "EventLog", "FleetTable", "GcsStatus", "TasksTable", "Timeline", "WorldMap"]
