"""Geometry the stages share: rigid transforms, the calibration file (intrinsics, ``base_T_camera``),
the ChArUco board, grasp rectangles and the deprojection of image grasps into the base frame."""
