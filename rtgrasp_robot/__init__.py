"""rtgrasp-robot: RT-Grasp on a Franka arm, from camera crop to logged trial."""

__version__ = "0.1.0"
