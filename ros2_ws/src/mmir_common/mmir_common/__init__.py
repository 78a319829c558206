"""What the MMIR nodes share: parameter specs, QoS, diagnostics, the main loop of a node.

:mod:`mmir_common.parameter_spec` is plain Python (the nodes' settings modules and their
tests import it without ROS); :mod:`mmir_common.node_runner` (declaring parameters, running
a node), :mod:`mmir_common.qos` and :mod:`mmir_common.diagnostics` need rclpy.
"""
