"""The ``bridge`` driver: the application's client of the franka bridge (``drivers/franka_bridge``)."""
