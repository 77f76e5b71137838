"""Ctrl-C, SIGTERM and SIGHUP stop a session at its next checkpoint (:mod:`rtgrasp_robot.stops`).

A service manager stops a session with SIGTERM and a closed terminal sends SIGHUP; both stop it
as Ctrl-C does: the trial loop brakes the arm and records the trial in progress as aborted, and
the process exits with ``128 + signal number`` (130, 143 or 129). The names are those of
:mod:`rtgrasp_robot.stops`, where the stages below the trial loop find them too.
"""

from __future__ import annotations

from rtgrasp_robot.stops import STOP_SIGNALS, StopSignal, StopSignals, active, checkpoint, interrupt_name

__all__ = ["STOP_SIGNALS", "StopSignal", "StopSignals", "active", "checkpoint", "interrupt_name"]
