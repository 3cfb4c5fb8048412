"""MCAP recording as rosbag2 writes it, reading it back, and recovering a cut file.

Profile ``ros2``; one schema per message type, named ``pkg/msg/Type``, encoding
``ros2msg``, whose data is the full definition text (the type's .msg text, then for each
dependency a line of 80 '=' and ``MSG: pkg/msg/Type`` with its text, from
``<prefix>/share/<pkg>/``); channels in ``cdr`` with ``offered_qos_profiles`` metadata
so latched topics replay as latched; message data exactly the CDR content (cdr.py).
A recorder never overwrites: a start with an existing ``record_path`` writes the next
free ``<stem>_<n>.mcap``. Each message is flushed into the file as it comes, in chunks
of about 1 KiB, so a writer killed mid-run loses at most its last chunk; ``close()``
writes the summary (a normal shutdown) and ``recover`` rewrites a file that lacks it.
"""
from __future__ import annotations

import importlib
import os
import re
import struct
import sys
import threading
import time
from pathlib import Path
from typing import Any, Iterator

from mcap.exceptions import InvalidMagic, McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.writer import CompressionType, Writer
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from .cdr import serialize

PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
              'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'}
_SEPARATOR = '=' * 80


def _share_dirs() -> list[Path]:
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    return [Path(p) / 'share' for p in prefixes]


def _interface_text(type_name: str) -> str:
    """Return the definition text of 'pkg/msg/T', 'pkg/srv/T_Response', 'pkg/action/T_Result'."""
    pkg, kind, name = type_name.split('/')
    sections = {'_Request': 0, '_Response': 1, '_Goal': 0, '_Result': 1, '_Feedback': 2}
    base, part = name, None
    for suffix, index in sections.items():
        if kind in ('srv', 'action') and name.endswith(suffix):
            base, part = name[:-len(suffix)], index
    for share in _share_dirs():
        path = share / pkg / kind / f'{base}.{kind}'
        if path.is_file():
            text = path.read_text()
            if part is not None:
                text = re.split(r'^---\s*$', text, flags=re.M)[part]
            return text.strip('\n') + '\n'
    raise FileNotFoundError(f'no interface definition for {type_name}')


def _dependencies(pkg: str, text: str) -> list[str]:
    deps = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        if len(tokens) > 1 and ('=' in tokens[1] or tokens[2:3] == ['=']):
            continue  # a constant
        field_type = tokens[0]
        field_type = re.sub(r'\[.*\]$', '', field_type).split('<=')[0]
        if field_type in PRIMITIVES:
            continue
        if field_type == 'Header':
            field_type = 'std_msgs/Header'
        parts = field_type.split('/')
        full = f'{parts[0]}/msg/{parts[-1]}' if len(parts) > 1 else f'{pkg}/msg/{parts[0]}'
        deps.append(full)
    return deps


def definition_text(type_name: str) -> str:
    """Full ros2msg definition text of a type with its dependencies (rosbag2 layout)."""
    top = _interface_text(type_name)
    seen: list[str] = []
    stack = _dependencies(type_name.split('/')[0], top)
    while stack:
        dep = stack.pop(0)
        if dep in seen:
            continue
        seen.append(dep)
        stack += _dependencies(dep.split('/')[0], _interface_text(dep))
    parts = [top]
    for dep in seen:
        parts.append(f'{_SEPARATOR}\nMSG: {dep}\n{_interface_text(dep)}')
    return '\n'.join(parts)


def type_name_of(msg: Any) -> str:
    """'pkg/msg/Type' (or srv/action part type) of a message instance."""
    module = type(msg).__module__.split('.')
    return f'{module[0]}/{module[1]}/{type(msg).__name__}'


def message_class(type_name: str) -> type:
    """Return the Python class of 'pkg/msg/Type' (also srv/action parts, e.g. X_Response)."""
    pkg, kind, name = type_name.split('/')
    module = importlib.import_module(f'{pkg}.{kind}')
    if kind in ('srv', 'action'):
        for suffix in ('_Request', '_Response', '_Goal', '_Result', '_Feedback'):
            if name.endswith(suffix):
                return getattr(getattr(module, name[:-len(suffix)]), suffix[1:])
    return getattr(module, name)


def _duration_yaml(indent: str, key: str) -> str:
    return f'{indent}{key}:\n{indent}  sec: 9223372036\n{indent}  nsec: 854775807\n'


def qos_yaml(qos: QoSProfile) -> str:
    """``offered_qos_profiles`` text (a YAML list of one profile) in rosbag2 Jazzy style."""
    reliability = 'reliable' if qos.reliability == ReliabilityPolicy.RELIABLE else 'best_effort'
    durability = ('transient_local' if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
                  else 'volatile')
    return (f'- history: keep_last\n  depth: {qos.depth}\n  reliability: {reliability}\n'
            f'  durability: {durability}\n' + _duration_yaml('  ', 'deadline')
            + _duration_yaml('  ', 'lifespan') + '  liveliness: automatic\n'
            + _duration_yaml('  ', 'liveliness_lease_duration')
            + '  avoid_ros_namespace_conventions: false\n')


def qos_from_yaml(text: str) -> QoSProfile:
    """Return the QoS profile a recorded channel was offered with (reliability, latching)."""
    depth = int(re.search(r'depth:\s*(\d+)', text).group(1)) if 'depth' in text else 1
    qos = QoSProfile(depth=max(depth, 1))
    qos.reliability = (ReliabilityPolicy.BEST_EFFORT if 'best_effort' in text
                       else ReliabilityPolicy.RELIABLE)
    qos.durability = (DurabilityPolicy.TRANSIENT_LOCAL if 'transient_local' in text
                      else DurabilityPolicy.VOLATILE)
    return qos


def _open_free(path: Path):
    """Create and open the first of ``path``, ``<stem>_1<suffix>``, ... that is free."""
    path.parent.mkdir(parents=True, exist_ok=True)
    for n in range(100_000):
        candidate = path if n == 0 else path.with_name(f'{path.stem}_{n}{path.suffix}')
        try:
            return candidate, open(candidate, 'xb')
        except FileExistsError:
            continue
    raise FileExistsError(f'{path}: no free recording name left')


class McapRecorder:
    """Thread-safe writer of ROS messages into a new MCAP file (``path`` or the next free)."""

    def __init__(self, path: str | Path) -> None:
        self.path, self._file = _open_free(Path(path))
        self._writer = Writer(self._file, compression=CompressionType.ZSTD, chunk_size=1024)
        self._writer.start(profile='ros2', library='grasp_planner_ros')
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._sequence = 0
        self._lock = threading.Lock()
        self._closed = False

    def write(self, topic: str, msg: Any, qos: QoSProfile, stamp_ns: int | None = None
              ) -> None:
        """Append ``msg`` on ``topic`` (CDR), registering schema and channel on first use."""
        type_name = type_name_of(msg)
        data = serialize(msg)
        now = stamp_ns if stamp_ns is not None else time.time_ns()
        with self._lock:
            if self._closed:
                return
            if type_name not in self._schemas:
                self._schemas[type_name] = self._writer.register_schema(
                    name=type_name, encoding='ros2msg',
                    data=definition_text(type_name).encode())
            if topic not in self._channels:
                self._channels[topic] = self._writer.register_channel(
                    topic=topic, message_encoding='cdr', schema_id=self._schemas[type_name],
                    metadata={'offered_qos_profiles': qos_yaml(qos)})
            self._sequence += 1
            self._writer.add_message(self._channels[topic], log_time=now, data=data,
                                     publish_time=now, sequence=self._sequence)
            self._file.flush()

    def close(self) -> None:
        """Finish the file (summary and footer); later writes are ignored."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._writer.finish()
            self._file.close()


def _decode(schema, channel, message) -> tuple[str, str, Any, int, str]:
    parts = schema.name.split('/')
    type_name = schema.name if len(parts) == 3 else f'{parts[0]}/msg/{parts[1]}'
    msg = deserialize_message(message.data, message_class(type_name))
    return (channel.topic, type_name, msg, message.log_time,
            channel.metadata.get('offered_qos_profiles', ''))


def _records(path: str | Path) -> Iterator[tuple[Any, Any, Any]]:
    """Yield (schema, channel, message) records, indexed or streamed (see read_messages)."""
    with open(path, 'rb') as handle:
        try:
            records = list(make_reader(handle).iter_messages())
        except Exception:  # any failure of the index: stream the file below
            # A cut file may end in bytes that look like a footer pointing anywhere:
            # mcap then raises McapError, EOFError, struct.error, ValueError or OSError.
            records = None
        if records is not None:
            yield from records
            return
        handle.seek(0)
        stream = NonSeekingReader(handle)
        try:
            # In file order: a time-ordered read collects everything first and so
            # would lose every message at the damage.
            yield from stream.iter_messages(log_time_order=False)
        except InvalidMagic as exc:
            raise ValueError(f'not an MCAP file ({exc})') from None
        except (McapError, EOFError, struct.error):
            return  # truncated: everything before the damage has been read


def recover(source: str | Path, target: str | Path) -> int:
    """Rewrite a recording cut short (no summary) into a complete file; return messages.

    Everything up to the damage is kept with its schemas, channels and times;
    ``target`` is written atomically (it may be ``source``).
    """
    source, target = Path(source), Path(target)
    tmp = target.with_name(f'.{target.name}.{os.getpid()}.tmp')
    count = 0
    try:
        with open(tmp, 'wb') as out:
            writer = Writer(out, compression=CompressionType.ZSTD)
            writer.start(profile='ros2', library='grasp_planner_ros')
            schemas: dict[int, int] = {}
            channels: dict[int, int] = {}
            for schema, channel, message in _records(source):
                if schema.id not in schemas:
                    schemas[schema.id] = writer.register_schema(
                        name=schema.name, encoding=schema.encoding, data=schema.data)
                if channel.id not in channels:
                    channels[channel.id] = writer.register_channel(
                        topic=channel.topic, message_encoding=channel.message_encoding,
                        schema_id=schemas[schema.id], metadata=dict(channel.metadata))
                writer.add_message(channels[channel.id], log_time=message.log_time,
                                   data=message.data, publish_time=message.publish_time,
                                   sequence=message.sequence)
                count += 1
            writer.finish()
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
    return count


def read_messages(path: str | Path) -> Iterator[tuple[str, str, Any, int, str]]:
    """(topic, type name, message, log time ns, offered QoS text) of every record.

    A complete file is read through its index; a file cut short (a writer killed
    mid-write) is streamed up to its last complete record. A file that is no MCAP at
    all raises ValueError.
    """
    for schema, channel, message in _records(path):
        yield _decode(schema, channel, message)
