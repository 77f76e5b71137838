"""Grasping sessions: the trial loop, its journal and its summary."""
