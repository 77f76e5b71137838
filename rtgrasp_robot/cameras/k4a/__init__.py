"""The ``k4a`` camera: an Azure Kinect through pyk4a, live or from an MKV recording."""
