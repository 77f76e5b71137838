"""Grasping sessions: the trial loop, readying the arm and the operator; the journal they write is in
:mod:`rtgrasp_robot.record`, its summary in :mod:`rtgrasp_robot.reports`."""
