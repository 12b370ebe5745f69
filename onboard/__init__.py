"""The onboard companion: autopilot adapter, behaviour tree, emergency protocol."""
