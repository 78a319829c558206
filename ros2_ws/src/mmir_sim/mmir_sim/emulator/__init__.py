"""The MCU emulator: the robot's firmware around the dynamic model, on loopback UDP or a pty.

It stands in for the real robot beside the simulator: it runs the model, and speaks the
link protocol of the hardware driver (``mmir_driver.protocol``), on which it depends (the
driver knows nothing of it). :mod:`.firmware` is the firmware's behaviour (no I/O),
:mod:`.faults` the fault injection, :mod:`.mcu_emulator` the program.
"""
