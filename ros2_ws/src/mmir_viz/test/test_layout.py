"""The checked-in Foxglove layout is the generated one, and every path in it exists."""

import json
import re
from pathlib import Path

import pytest
from rosbags.typesys import Stores, get_typestore

from mmir_bag.topics import TopicSelection
from mmir_msgtypes.definitions import ensure_type
from mmir_viz.layout import TOPIC_TYPES, layout_json, layout_path, main

SOURCE = Path(__file__).resolve().parent.parent / 'layouts' / 'mmir.json'


def _strings(node):
    if isinstance(node, dict):
        for value in node.values():
            yield from _strings(value)
    elif isinstance(node, list):
        for value in node:
            yield from _strings(value)
    elif isinstance(node, str):
        yield node


def test_checked_in_and_installed_layout_equal_the_generated():
    assert SOURCE.read_text(encoding='utf-8') == layout_json(), (
        'regenerate: generate_layout --out layouts/mmir.json'
    )
    assert layout_path().read_text(encoding='utf-8') == layout_json()


def test_every_message_path_names_a_field_of_its_topic():
    store = get_typestore(Stores.ROS2_JAZZY)
    paths = [s for s in _strings(json.loads(layout_json())) if re.fullmatch(r'/[\w/]+\.[\w.]+', s)]
    assert len(paths) >= 12
    for path in paths:
        topic, *fields = path.split('.')
        msgtype = TOPIC_TYPES[topic]
        ensure_type(store, msgtype)
        for field in fields:
            fielddefs = dict(store.fielddefs[msgtype][1])
            assert field in fielddefs, f'{path}: {msgtype} has no field {field}'
            _, detail = fielddefs[field]
            msgtype = detail if isinstance(detail, str) else msgtype


def test_a_recorded_bag_has_what_the_layout_shows():
    """The recorder's default topics cover every panel but the live camera."""
    recorded = TopicSelection()
    for topic in TOPIC_TYPES:
        assert recorded(topic) or topic.startswith('/camera/'), topic
    topics = set(_strings(json.loads(layout_json())))
    assert '/robot_description' in topics


def test_generate_layout_check_detects_drift(tmp_path, capsys):
    good = tmp_path / 'good.json'
    assert main(['--out', str(good)]) == 0
    assert main(['--check', str(good)]) == 0
    stale = tmp_path / 'stale.json'
    stale.write_text(good.read_text().replace('base_link', 'base_footprint'))
    assert main(['--check', str(stale)]) == 1
    assert 'differs' in capsys.readouterr().err
    assert main(['--check', str(tmp_path / 'missing.json')]) == 2


@pytest.mark.parametrize('panel', ['3D', 'Image', 'Plot', 'StateTransitions', 'Indicator'])
def test_layout_has_the_panels(panel):
    assert any(key.startswith(f'{panel}!') for key in json.loads(layout_json())['configById'])


def _leaves(node):
    if isinstance(node, str):
        return [node]
    assert node['direction'] in ('row', 'column') and 0 < node['splitPercentage'] < 100
    return _leaves(node['first']) + _leaves(node['second'])


def test_layout_is_in_the_apps_import_format():
    data = json.loads(layout_json())
    assert set(data) == {'configById', 'globalVariables', 'userNodes', 'playbackConfig', 'layout'}
    leaves = _leaves(data['layout'])
    assert sorted(leaves) == sorted(data['configById']) and len(set(leaves)) == len(leaves)
    assert len(leaves) == 9
    three_d = next(v for k, v in data['configById'].items() if k.startswith('3D!'))
    assert three_d['followTf'] == 'base_link' and three_d['foxglovePanelTitle'] == 'robot'
    assert three_d['layers']['urdf']['topic'] == '/robot_description'
