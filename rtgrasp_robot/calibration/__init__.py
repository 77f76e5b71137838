"""Hand-eye calibration: the pose set, collection, the solvers, the check and the samples on disk; the
ChArUco board itself is :mod:`rtgrasp_robot.geometry.board`, the ``handeye`` section :mod:`rtgrasp_robot.workcell.hand_eye`.

Eye-to-hand (the default, as in the paper): the camera is fixed and the board is on the flange;
the result is ``base_T_camera``. Eye-in-hand: the camera is on the flange and the board lies
still; the result is ``tcp_T_camera``.
"""
