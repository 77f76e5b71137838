"""Rerun logs of trials: one ``.rrd`` per trial, written phase by phase and read back."""
