"""Message definitions: the rosbags type store of Jazzy plus installed packages' .msg files.

rosbags knows the standard Jazzy messages; everything else (mmir_msgs and any other package
installed in the workspace) is registered from ``share/<package>/msg/<Name>.msg`` of the
ament index, so the definitions and RIHS01 type hashes a bag stores, or the Foxglove bridge
sends as a schema, are the ones the installed packages were built from.
"""

from __future__ import annotations

from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore


class UnknownTypeError(LookupError):
    """A message type is neither in the Jazzy type store nor installed as a .msg file."""


def _share_msg_file(msgtype: str) -> Path | None:
    """``share/<pkg>/msg/<Name>.msg`` of an installed package, or None."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    package, kind, name = msgtype.split('/')
    try:
        share = Path(get_package_share_directory(package))
    except (PackageNotFoundError, ValueError):
        return None
    path = share / kind / f'{name}.msg'
    return path if path.is_file() else None


def ensure_type(store: Typestore, msgtype: str) -> None:
    """Register ``msgtype`` (``pkg/msg/Name``) and the types it uses, if not yet known.

    Raises UnknownTypeError when no definition is found.
    """
    pending = [msgtype]
    while pending:
        name = pending.pop()
        if name in store.fielddefs:
            continue
        if name.count('/') != 2:
            raise UnknownTypeError(f'{name}: not a pkg/msg/Name message type')
        path = _share_msg_file(name)
        if path is None:
            raise UnknownTypeError(
                f'{name}: no definition in the Jazzy type store or in an '
                'installed package share/ folder'
            )
        types = get_types_from_msg(path.read_text(encoding='utf-8'), name)
        store.register(types)
        for _, (_, fields) in types.items():
            for _, fieldtype in fields:
                pending.extend(_referenced_types(fieldtype))


def _referenced_types(fieldtype) -> list[str]:
    """Names of message types a rosbags field description refers to."""
    from rosbags.interfaces import Nodetype

    kind, detail = fieldtype
    if kind == Nodetype.NAME:
        return [detail]
    if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        return _referenced_types(detail[0])
    return []


def make_typestore(
    extra_types: tuple[str, ...] = ('mmir_msgs/msg/ModulePoses', 'mmir_msgs/msg/GaitCommand'),
) -> Typestore:
    """The Jazzy type store with ``extra_types`` registered from installed packages.

    Types that are not installed are skipped (a bag's own definitions can still supply them).
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    for msgtype in extra_types:
        try:
            ensure_type(store, msgtype)
        except UnknownTypeError:
            continue
    return store
