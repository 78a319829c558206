"""The package imports from the built workspace and is registered in the ament index."""

import importlib

from ament_index_python.packages import get_package_share_directory


def test_imports():
    module = importlib.import_module('mmir_msgtypes')
    assert module.__doc__


def test_in_ament_index():
    share = get_package_share_directory('mmir_msgtypes')
    assert share.endswith('mmir_msgtypes')
