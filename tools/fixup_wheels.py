"""Rewrite the wheel build machine's paths in the ROS 2 wheels' exported CMake files.

The ros-jazzy-* wheels ship ``share/**/*__rosidl_generator_pyExport.cmake`` files naming
``/opt/python/cp3NN-cp3NN/include/python3.NN`` and
``/opt/python/cp3NN-cp3NN/lib/python3.NN/site-packages/numpy/_core/include``; CMake then fails
with "Imported target ... includes non-existent path". This rewrites them to this interpreter's
include directory and numpy's. Idempotent. Run with the venv's python:

    .venv/bin/python tools/fixup_wheels.py
"""

import pathlib
import re
import sys
import sysconfig

import numpy

NUMPY_RE = re.compile(
    r'/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/_core/include'
)
PYINC_RE = re.compile(r'/opt/python/cp3\d+-cp3\d+/include/python3\.\d+')


def fix_text(text: str, python_include: str, numpy_include: str) -> str:
    """Return text with the build machine's numpy and Python include paths replaced."""
    text = NUMPY_RE.sub(numpy_include, text)
    return PYINC_RE.sub(python_include, text)


def main() -> int:
    """Fix every exported CMake file of this venv; non-zero if build-machine paths remain."""
    prefix = pathlib.Path(sys.prefix)
    python_include = sysconfig.get_paths()['include']
    numpy_include = numpy.get_include()
    changed = 0
    for path in (prefix / 'share').glob('**/*__rosidl_generator_pyExport.cmake'):
        text = path.read_text()
        fixed = fix_text(text, python_include, numpy_include)
        if fixed != text:
            path.write_text(fixed)
            changed += 1
    cmake_files = (prefix / 'share').glob('**/*.cmake')
    left = [str(p) for p in cmake_files if '/opt/python/' in p.read_text()]
    print(f'fixup_wheels: rewrote {changed} file(s); include {python_include}')
    print(f'fixup_wheels: numpy include {numpy_include}')
    if left:
        print('fixup_wheels: paths of the wheel build machine remain in: ' + ', '.join(left))
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
