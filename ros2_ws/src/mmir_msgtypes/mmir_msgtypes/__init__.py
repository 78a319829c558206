"""ROS message types by name: their definitions and their Python classes.

What the tools that handle any topic share (the bag recorder and player, the Foxglove
bridge), below all of them, so that installing one pulls in none of the others.
"""
