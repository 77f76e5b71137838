"""Evaluation: the rectangle metric and the harness behind ``rtgrasp-robot eval``."""
