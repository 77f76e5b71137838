"""Reading configuration: the typed loader (``setting()``), input and output files, built-in and
shipped files. It names no stage; the workcell's composition is :mod:`rtgrasp_robot.workcell`."""
