"""The ground control station: the planner (pure) and the GCS service around it."""
