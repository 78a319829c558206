"""Simulator of the MMIR inchworm robot: the dynamic model (mmir-model) and the simulator node."""
