"""Rigid transforms and the deprojection of image grasps into the robot's base frame."""
