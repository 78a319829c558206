"""How the model's hot compiled functions are built.

``compiled`` is numba's ``njit`` (cached beside the source) without its
reference counting of arrays. The functions it builds allocate nothing: they
work in scratch arrays their caller made. Without the flag, the atomic
increments and decrements of array reference counts took about two thirds
of the kernel's time (perf, 10 s benchmark run: 18 ms with, 7.5 ms without).
"""

from numba import njit

compiled = njit(cache=True, _nrt=False)
