"""Incremental uniform grid on SO(3) from the Hopf fibration (paper 3.1).

Yershova, Jain, LaValle, Mitchell (IJRR 2010): HEALPix cells on S2 (nested
scheme, Nside = 2^l, 12 * 4^l cells) times a circle S1 (6 * 2^l points) give
72 * 8^l rotations at level l, each cell splitting into 8 children at level l+1.
A request for n rotations takes the first n of the level that holds at least n,
in radical-inverse order over the cell hierarchy: the first 72 * 8^j elements
visit every level-j cell once, so every prefix is well spread. Deterministic.
"""
from __future__ import annotations

import numpy as np

_JRLL = np.array([2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4])
_JPLL = np.array([1, 3, 5, 7, 0, 2, 4, 6, 1, 3, 5, 7])
# Spread orders: base pixels alternate hemispheres, circle points alternate halves,
# and the 8 children (S2 sub-pixel, S1 half) alternate opposite corners.
_BASE_PIXELS = np.array([0, 10, 5, 3, 8, 6, 1, 11, 4, 2, 9, 7])
_BASE_PSI = np.array([0, 3, 1, 4, 2, 5])
_CHILDREN = np.array([(0, 0), (3, 1), (1, 0), (2, 1), (3, 0), (0, 1), (2, 0), (1, 1)])


def healpix_nest_centres(nside: int, pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(theta, phi) in radians of nested-scheme HEALPix pixel centres (Gorski et al. 2005)."""
    npface = nside * nside
    face = pixels // npface
    ipf = pixels % npface
    ix = np.zeros_like(ipf)
    iy = np.zeros_like(ipf)
    for bit in range(max(1, nside.bit_length())):
        ix |= ((ipf >> (2 * bit)) & 1) << bit
        iy |= ((ipf >> (2 * bit + 1)) & 1) << bit
    jr = _JRLL[face] * nside - (ix + iy) - 1
    nr = np.where(jr < nside, jr, np.where(jr > 3 * nside, 4 * nside - jr, nside))
    z = np.where(jr < nside, 1.0 - nr ** 2 / (3.0 * npface),
                 np.where(jr > 3 * nside, -1.0 + nr ** 2 / (3.0 * npface),
                          (2 * nside - jr) * 2.0 / (3.0 * nside)))
    kshift = np.where((jr >= nside) & (jr <= 3 * nside), (jr - nside) & 1, 0)
    jp = (_JPLL[face] * nr + ix - iy + 1 + kshift) // 2
    jp = np.where(jp > 4 * nside, jp - 4 * nside, jp)
    jp = np.where(jp < 1, jp + 4 * nside, jp)
    phi = (jp - (kshift + 1) * 0.5) * (np.pi / 2.0 / nr)
    return np.arccos(np.clip(z, -1.0, 1.0)), phi


def hopf_to_quaternion(theta: np.ndarray, phi: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Convert Hopf coordinates (rad) to unit quaternions (N,4), (x, y, z, w) order."""
    w = np.cos(theta / 2) * np.cos(psi / 2)
    x = np.cos(theta / 2) * np.sin(psi / 2)
    y = np.sin(theta / 2) * np.cos(phi + psi / 2)
    z = np.sin(theta / 2) * np.sin(phi + psi / 2)
    return np.stack([x, y, z, w], axis=1)


def level_for(count: int) -> int:
    """Smallest level l with 72 * 8^l >= count."""
    level = 0
    while 72 * 8 ** level < count:
        level += 1
    return level


def so3_grid(count: int) -> np.ndarray:
    """Return the first ``count`` rotations of the grid as (count,4) xyzw quaternions."""
    if count <= 0:
        raise ValueError(f'orientation count must be positive, got {count}')
    level = level_for(count)
    k = np.arange(count, dtype=np.int64)
    base = k % 72
    pix = _BASE_PIXELS[base // 6]
    psi = _BASE_PSI[base % 6]
    rest = k // 72
    for _ in range(level):
        child = _CHILDREN[rest % 8]
        pix = pix * 4 + child[:, 0]
        psi = psi * 2 + child[:, 1]
        rest //= 8
    nside = 2 ** level
    theta, phi = healpix_nest_centres(nside, pix)
    psi_angle = (psi + 0.5) * (2.0 * np.pi / (6 * 2 ** level))
    return hopf_to_quaternion(theta, phi, psi_angle)
