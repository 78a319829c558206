"""Command lines of the stack's programs: errors in one line (no ROS import)."""

from __future__ import annotations

import argparse


class OneLineArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``PROG: error: ...``, exit status 2.

    argparse prints the usage before the error; ``--help`` still shows it.
    """

    def error(self, message):
        self.exit(2, f'{self.prog}: error: {message}\n')
