"""One licence: the LICENSE file is the Apache License 2.0 that every package declares."""

import re
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_declares_the_licence_of_the_license_file():
    text = (ROOT / 'LICENSE').read_text(encoding='utf-8')
    assert text.lstrip().startswith('Apache License\n                           Version 2.0')
    assert 'TERMS AND CONDITIONS FOR USE, REPRODUCTION, AND DISTRIBUTION' in text
    manifests = sorted((ROOT / 'ros2_ws').glob('*/*/package.xml'))
    assert len(manifests) >= 11
    for manifest in manifests:
        assert ET.parse(manifest).getroot().findtext('license') == 'Apache-2.0', manifest
        setup = manifest.with_name('setup.py')
        if setup.is_file():
            assert re.search(r"license='Apache-2\.0'", setup.read_text()), setup
