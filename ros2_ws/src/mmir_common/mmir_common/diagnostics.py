"""The stack's /diagnostics statuses: named ``<node name>: <task>``, with a hardware id.

As diagnostic_updater names them, so an aggregator or Foxglove's diagnostics panel groups
every status by the node that sent it (a remapped node name included).
"""

from __future__ import annotations

from collections.abc import Mapping

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def diagnostic_status(
    node, task: str, hardware_id: str, level: bytes, message: str, values: Mapping[str, object]
) -> DiagnosticStatus:
    """One status ``<node name>: <task>``; values as key/value text pairs."""
    return DiagnosticStatus(
        level=level,
        name=f'{node.get_name()}: {task}',
        message=message,
        hardware_id=hardware_id,
        values=[KeyValue(key=str(key), value=str(value)) for key, value in values.items()],
    )


def diagnostic_array(stamp: Time, *statuses: DiagnosticStatus) -> DiagnosticArray:
    """A DiagnosticArray of the statuses, stamped."""
    array = DiagnosticArray(status=list(statuses))
    array.header.stamp = stamp
    return array
