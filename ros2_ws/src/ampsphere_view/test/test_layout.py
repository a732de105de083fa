"""The shipped Foxglove layout names topics and fields the graph and the view really have."""

import json
from pathlib import Path

from ampsphere_bag.msgdefs import MessageDefinitionSource, parse_fields

LAYOUT = Path(__file__).resolve().parent.parent / 'layouts' / 'ampsphere.json'
TYPES = {'/ampsphere/state': 'ampsphere_msgs/RobotState',
         '/ampsphere/roll_pid/state': 'ampsphere_msgs/PidState',
         '/ampsphere/receiver/status': 'ampsphere_msgs/ReceiverStatus'}
VIEW_TOPICS = {'/ampsphere/view/scene', '/ampsphere/view/world',
               '/ampsphere/camera/image/compressed', '/ampsphere/camera/camera_info',
               '/ampsphere/cmd_vel'}


def test_layout_plots_fields_that_exist():
    """If a plotted field were misspelt or gone from its message, then this fails."""
    layout = json.loads(LAYOUT.read_text())
    defs = MessageDefinitionSource()
    panels = layout['configById']
    assert {k.split('!')[0] for k in panels} >= {'3D', 'Image', 'Plot', 'RawMessages'}
    plotted = [p['value'] for k, v in panels.items() if k.startswith('Plot') for p in v['paths']]
    assert {'/ampsphere/state.speed', '/ampsphere/state.theta',
            '/ampsphere/state.battery_voltage'} <= set(plotted)
    for path in plotted:
        topic, field = path.split('.', 1)
        names = {f.name for f in parse_fields(defs.text(TYPES[topic]), 'ampsphere_msgs')}
        assert field in names, path
    assert panels['RawMessages!receiver']['topicPath'] in TYPES
    used = set(panels['3D!ampsphere']['topics']) | {panels['Image!camera']['imageMode'][k]
                                                     for k in ('imageTopic',
                                                               'calibrationTopic')}
    used.add(panels['Teleop!cmdvel']['topic'])
    assert used <= VIEW_TOPICS


def test_every_panel_of_the_layout_is_placed():
    layout = json.loads(LAYOUT.read_text())

    def leaves(node):
        if isinstance(node, str):
            return [node]
        return leaves(node['first']) + leaves(node['second'])

    assert sorted(leaves(layout['layout'])) == sorted(layout['configById'])
