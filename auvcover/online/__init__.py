"""The on-line pipeline: what runs on the vehicle, above the simulator."""
