"""The ``rtgrasp-server`` predictor: RT-Grasp served by an OpenAI-compatible chat server."""
