"""The ground control station: the planner (pure), the GCS service, the dashboard."""
