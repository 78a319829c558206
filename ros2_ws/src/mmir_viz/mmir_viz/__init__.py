"""Seeing the MMIR robot: Foxglove WebSocket bridge, Foxglove layout, state publisher."""
