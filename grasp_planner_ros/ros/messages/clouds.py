"""sensor_msgs/PointCloud2 <-> numpy: the x, y, z of a cloud as an (N,3) array (m).

Organised (height > 1) or not, x, y and z as FLOAT32 or FLOAT64 at any offsets and any
point_step, row padding (row_step > width x point_step), either byte order; points with
a NaN or infinite coordinate dropped. Read with one numpy structured view of the data,
without a copy per point (sensor_msgs_py.point_cloud2.read_points gives the same rows;
the tests compare the two). Every way a message can be malformed raises CloudError with
the field's name.
"""
from __future__ import annotations

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

TYPES = {PointField.FLOAT32: 'f4', PointField.FLOAT64: 'f8'}


class CloudError(ValueError):
    """A PointCloud2 that cannot be read: the message names the field and the problem."""


def is_empty(msg: PointCloud2) -> bool:
    """Whether a request's cloud field was left unset (no points, no data)."""
    return msg.width * msg.height == 0 and len(msg.data) == 0


def cloud_xyz(msg: PointCloud2, where: str = 'scene_cloud') -> np.ndarray:
    """Return the finite points (N,3, m, the message's frame) of a PointCloud2.

    float32 where every coordinate is FLOAT32, else float64 (as the fields hold them).
    """
    fields = {f.name: f for f in msg.fields}
    missing = [n for n in 'xyz' if n not in fields]
    if missing:
        raise CloudError(f'{where}: no {", ".join(missing)} field (has '
                         f'{", ".join(sorted(fields)) or "no fields"})')
    order = '>' if msg.is_bigendian else '<'
    formats = []
    for n in 'xyz':
        f = fields[n]
        if f.datatype not in TYPES:
            raise CloudError(f'{where}: field {n} has datatype {f.datatype}; '
                             'x, y and z must be FLOAT32 (7) or FLOAT64 (8)')
        if f.count not in (0, 1):
            raise CloudError(f'{where}: field {n} has count {f.count}, expected 1')
        end = f.offset + int(TYPES[f.datatype][1])
        if end > msg.point_step:
            raise CloudError(f'{where}: field {n} (offset {f.offset}) does not fit in '
                             f'point_step {msg.point_step}')
        formats.append(order + TYPES[f.datatype])
    count = msg.width * msg.height
    if msg.row_step < msg.width * msg.point_step:
        raise CloudError(f'{where}: row_step {msg.row_step} is less than width x point_step '
                         f'({msg.width} x {msg.point_step})')
    if len(msg.data) != msg.row_step * msg.height:
        raise CloudError(f'{where}: data holds {len(msg.data)} bytes, row_step x height is '
                         f'{msg.row_step} x {msg.height} = {msg.row_step * msg.height}')
    if count == 0:
        return np.zeros((0, 3))
    raw = np.frombuffer(memoryview(msg.data), dtype=np.uint8).reshape(msg.height, msg.row_step)
    rows = np.ascontiguousarray(raw[:, :msg.width * msg.point_step]).reshape(-1)
    offsets = [fields[n].offset for n in 'xyz']
    if formats == [order + 'f4'] * 3 and offsets[1:] == [offsets[0] + 4, offsets[0] + 8]:
        # the common layout (x, y, z packed float32): one strided view, one copy
        xyz = np.ndarray((count, 3), dtype=formats[0], buffer=rows, offset=offsets[0],
                         strides=(msg.point_step, 4)).astype(np.float32)
    else:
        dtype = np.dtype({'names': list('xyz'), 'formats': formats, 'offsets': offsets,
                          'itemsize': msg.point_step})
        points = rows.view(dtype)
        xyz = np.column_stack([points['x'], points['y'], points['z']])
    # one sum per point instead of an (N, 3) reduction: NaN or inf in any coordinate gives
    # a non-finite sum (so do sums past the float range, far beyond any max_distance);
    # np.compress copies the kept rows four times faster than a boolean index
    return np.compress(np.isfinite(xyz[:, 0] + xyz[:, 1] + xyz[:, 2]), xyz, axis=0)


def xyz_cloud(points: np.ndarray, header: Header) -> PointCloud2:
    """Return an unorganised PointCloud2 of (N,3) points (m): FLOAT32 x, y, z, 12 bytes each."""
    p = np.ascontiguousarray(points, dtype='<f4').reshape(-1, 3)
    fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
              for i, n in enumerate('xyz')]
    return PointCloud2(header=header, height=1, width=len(p), fields=fields,
                       is_bigendian=False, point_step=12, row_step=12 * len(p),
                       data=p.tobytes(), is_dense=bool(np.all(np.isfinite(p))))
