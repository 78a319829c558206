"""What the MMIR nodes share: parameter specs, and the main loop that runs a node.

:mod:`mmir_common.parameter_spec` is plain Python (the nodes' settings modules and their
tests import it without ROS); :mod:`mmir_common.node_runner` needs rclpy.
"""
