"""Launch files of the MMIR stack and the sim/hardware backend switch."""
