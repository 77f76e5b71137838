"""The ``synthetic`` camera: ray-casts the mock workcell's table scene."""
