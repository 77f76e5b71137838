"""Hand-eye calibration: the ChArUco board, the pose set, the solvers, the samples on disk.

Eye-to-hand (the default, as in the paper): the camera is fixed and the board is on the flange;
the result is ``base_T_camera``. Eye-in-hand: the camera is on the flange and the board lies
still; the result is ``tcp_T_camera``.
"""
