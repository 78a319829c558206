"""The Docker image's rosdep layer sees every package of the workspace.

`rosdep install --from-paths src` runs before the sources are copied, on the package.xml
files alone: a package left out there is an unknown rosdep key to any package that
depends on it, and the image build stops.
"""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_xml_is_copied_before_rosdep_runs():
    dockerfile = (ROOT / 'docker' / 'Dockerfile').read_text(encoding='utf-8')
    before_rosdep = dockerfile[: dockerfile.index('rosdep install')]
    copied = set(
        re.findall(
            r'^COPY ros2_ws/src/(\w+)/package\.xml src/\1/package\.xml$',
            before_rosdep,
            re.MULTILINE,
        )
    )
    packages = {p.parent.name for p in (ROOT / 'ros2_ws' / 'src').glob('*/package.xml')}
    assert packages and copied == packages
