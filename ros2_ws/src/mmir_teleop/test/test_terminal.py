"""The terminal's key reading over a real pseudo-terminal (no curses screen, no ROS)."""

import contextlib
import os
import pty
import tty

import pytest

from mmir_teleop.command import Action
from mmir_teleop.terminal import CursesTerminal, TerminalLostError


@pytest.fixture
def pty_pair():
    master, slave = pty.openpty()
    tty.setcbreak(slave)  # as curses.cbreak() sets it: bytes arrive without a newline
    yield master, slave
    for fd in (master, slave):
        with contextlib.suppress(OSError):  # closed by the test
            os.close(fd)


def test_reads_keys_without_blocking(pty_pair):
    master, slave = pty_pair
    term = CursesTerminal(input_fd=slave)
    assert term.read_keys() == []  # nothing typed: returns at once
    os.write(master, b'\x1b[Aw ')
    assert term.read_keys() == [Action.FASTER, Action.FASTER, Action.STOP]


def test_lone_escape_is_a_key(pty_pair):
    master, slave = pty_pair
    term = CursesTerminal(input_fd=slave)
    os.write(master, b'\x1b')
    assert term.read_keys() == [None]


def test_hung_up_terminal_is_lost(pty_pair):
    master, slave = pty_pair
    term = CursesTerminal(input_fd=slave)
    os.close(master)
    with pytest.raises(TerminalLostError):
        term.read_keys()


def test_end_of_input_is_lost():
    read_end, write_end = os.pipe()
    os.close(write_end)
    term = CursesTerminal(input_fd=read_end)
    try:
        with pytest.raises(TerminalLostError, match='end of input'):
            term.read_keys()
    finally:
        os.close(read_end)
