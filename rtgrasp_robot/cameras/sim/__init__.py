"""The ``sim`` camera: a Kinect-like view of the simulated world."""
