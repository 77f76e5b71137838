"""The physics workcell: franky-sim's MuJoCo FR3 with the table, objects and camera, driven through
the real franka bridge and pylibfranka (``rtgrasp-robot run --world physics``).

:mod:`.config_physics` registers the ``physics`` world; :mod:`.world` runs the simulator and the
bridge as children; :mod:`.server` is the simulator process; :mod:`.mujoco_scene` adds the workcell to
franky-sim's scene; :mod:`.protocol` is what the two processes say.
"""
