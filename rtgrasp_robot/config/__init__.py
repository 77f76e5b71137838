"""Configuration: the workcell, the household objects and camera calibrations."""
