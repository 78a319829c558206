"""Hardware driver of the MMIR inchworm robot: the Cortex-M4 link over Wi-Fi/UDP or serial."""
