"""Motion planning: IK targets, Ruckig trajectories, their checks, and the pick sequence.

Planners only build inspectable objects; nothing here moves a robot.
"""
