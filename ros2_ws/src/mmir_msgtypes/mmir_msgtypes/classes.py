"""The Python class of a ROS message type named ``pkg/msg/Name`` (its installed package)."""

from __future__ import annotations

import importlib

from .definitions import UnknownTypeError


def message_class(msgtype: str):
    """The Python class of ``pkg/msg/Name``; raises UnknownTypeError if not installed."""
    package, kind, name = msgtype.split('/')
    try:
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError):
        raise UnknownTypeError(f'{msgtype}: Python message package not installed') from None
