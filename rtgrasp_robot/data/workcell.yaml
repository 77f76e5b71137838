# A workcell file. Run it with:
#   rtgrasp-robot run --objects household.yaml --config workcell.yaml
#
# It lists only what differs from the built-in simulated workcell (MuJoCo world, sim camera, mock
# driver, RT-Grasp with the shipped reasoning model, the built-in camera calibration); a key left out keeps its default.
# A relative path in this file resolves next to this file; one on the command line
# (--set camera.calibration=FILE) against the current folder. Uncomment and edit what differs.
name: my-workcell
robot:
  model: panda                    # panda or fr3
motion:
  speed_scale: 0.5                # fraction of the robot's velocity, acceleration and jerk limits
# camera:
#   type: files                   # sim (the default), files, k4a or femto
#   folder: frames                # recorded frames: <folder>/<object>-<k>/{color,depth}.png
#   calibration: calibration/lab.yaml   # from: rtgrasp-robot calibrate --config workcell.yaml --name lab
# driver:
#   type: bridge                  # mock (the default, simulated) or bridge (a Franka behind the franka bridge)
#   endpoint: tcp://10.0.0.2:5555
# predictor:
#   type: grconvnet               # rtgrasp (the default, with the shipped model rt-sim-tiny), geometric, grconvnet or rtgrasp-server
#   weights: runs/grconvnet-iw-0  # a run folder of: rtgrasp-robot train --arch grconvnet
# workspace:
#   x_m: [0.2, 0.8]               # TCP bounds in the base frame [m]
#   y_m: [-0.4, 0.4]
#   z_m: [0.0, 0.7]
# grasp:
#   force_n: 20.0                 # grasp force [N]
