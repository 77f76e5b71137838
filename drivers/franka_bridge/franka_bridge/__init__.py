"""The Franka bridge: runs on the robot's real-time PC next to libfranka and serves ZeroMQ.

Nothing here imports torch, transformers or the ``rtgrasp_robot`` application: the bridge
installs on the robot PC alone (``pip install drivers/franka_bridge``). The wire schema is in
:mod:`franka_bridge.protocol` and ``PROTOCOL.md``; both sides import that one module.
"""

from franka_bridge.protocol import PROTOCOL_VERSION

__all__ = ["PROTOCOL_VERSION"]
