"""The ``rtgrasp-robot`` command."""
