"""Every package declares what it uses: imports and launch files against package.xml."""

import ast
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / 'ros2_ws' / 'src'
PACKAGES = sorted(p.parent.name for p in SRC.glob('*/package.xml'))
# Started by the launch file where installed, deliberately not a dependency: a computer that
# only drives the robot installs no simulator (mmir_bringup's package.xml says so).
NOT_DEPENDED_ON = {'mmir_bringup': {'mmir_sim'}}


def exec_depends(package: str) -> set[str]:
    root = ET.parse(SRC / package / 'package.xml').getroot()
    return {e.text for tag in ('exec_depend', 'depend') for e in root.iter(tag)}


def imported_packages(path: Path) -> set[str]:
    """Top-level packages a Python file imports (absolute imports only)."""
    tree = ast.parse(path.read_text(encoding='utf-8'))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name.split('.')[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split('.')[0])
    return names


@pytest.mark.parametrize('package', PACKAGES)
def test_no_setup_py_uses_the_deprecated_tests_require(package):
    setup = SRC / package / 'setup.py'
    if setup.is_file():
        text = setup.read_text(encoding='utf-8')
        assert 'tests_require' not in text
        assert "extras_require={'test': ['pytest']}" in text


@pytest.mark.parametrize('package', PACKAGES)
def test_every_workspace_package_a_module_imports_is_a_dependency(package):
    own = {package}
    used = set()
    for path in (
        (SRC / package / package).rglob('*.py') if (SRC / package / package).is_dir() else ()
    ):
        used |= {name for name in imported_packages(path) if name.startswith('mmir_')}
    missing = used - own - exec_depends(package)
    assert not missing, f'{package} imports {sorted(missing)} without an exec_depend'


@pytest.mark.parametrize(
    'launch', sorted(SRC.glob('*/launch/*.launch.py')), ids=lambda path: path.name
)
def test_every_launch_file_declares_what_it_imports_and_starts(launch):
    package = launch.parents[1].name
    text = launch.read_text(encoding='utf-8')
    used = imported_packages(launch) - {'os', 'sys', package}
    used |= set(re.findall(r"package='([a-z0-9_]+)'", text))
    used |= set(re.findall(r"get_package_share_directory\('([a-z0-9_]+)'\)", text))
    used |= {'ament_index_python'} if 'ament_index_python' in text else set()
    missing = used - {package} - exec_depends(package) - NOT_DEPENDED_ON.get(package, set())
    assert not missing, f'{launch.name} uses {sorted(missing)}: not in {package}/package.xml'
