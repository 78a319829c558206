"""Files generated from data and checked in: print, write, or check one (no ROS).

The URDF (``generate_urdf``) and the Foxglove layout (mmir_viz ``generate_layout``) are
generated, checked in, and tested for drift; ``emit`` is their common command-line end.
"""

from __future__ import annotations

import sys
from pathlib import Path


def emit(
    prog: str, text: str, out: str | None, check: str | None, source: str, regenerate: str
) -> int:
    """Write ``text`` to ``out``, compare it with ``check``, or print it; the exit status.

    0: written, printed, or ``check`` is identical; 1: ``check`` differs (one line on stderr
    naming ``source`` and the ``regenerate`` command); 2: ``check`` cannot be read.
    """
    if check:
        try:
            same = Path(check).read_text(encoding='utf-8') == text
        except OSError as error:
            print(f'{prog}: error: {check}: {error.strerror}', file=sys.stderr)
            return 2
        if not same:
            print(
                f'{prog}: {check} differs from {source}: regenerate with {regenerate}',
                file=sys.stderr,
            )
            return 1
        return 0
    if out:
        Path(out).write_text(text, encoding='utf-8')
    else:
        sys.stdout.write(text)
    return 0
