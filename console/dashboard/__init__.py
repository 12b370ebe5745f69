"""`acw dashboard`: the operator's Textual app attached to a running GCS (docs/dashboard.md).

The app talks to the GCS only through a `DashboardSource` (source.py), so the widgets
never depend on the transport; `gcs_source.py` binds it to the GCS client.
"""
