"""The ``mock`` driver: kinematic execution in the mock workcell's table scene."""
