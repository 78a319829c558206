"""Robot description of the MMIR inchworm robot: physical parameters, URDF, frames."""
