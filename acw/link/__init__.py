"""The MAVLink link layer shared by GCS, companions and tools (issue 4)."""
