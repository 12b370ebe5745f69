"""A PX4-style MAVLink SITL simulator of N vehicles in one process."""
