"""The ``files`` camera: replays recorded RGB + depth frames from a folder."""
