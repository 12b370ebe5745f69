"""acw: aerial co-workers.

The shared core: task and world models, configuration, the energy model, the MAVLink
dialect and the link layer. Everything here is used by the GCS (`gcs`), the companion
(`onboard`) and the simulator (`sitl_stub`) alike, so each concept is defined once.
"""

__version__ = "0.1.0"
