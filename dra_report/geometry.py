"""Capsules, conservative capsule fitting of robot collision geometry, and distances.

The separation distance ``d_H(t)`` of METHOD.md section 1 is the smallest surface-to-surface
distance between the human capsules and the robot geometry. Two modes:

- **capsule mode** (the default, the hot path): the robot links are covered by capsules fitted
  once to the URDF collision geometry (:func:`robot_capsules`, cached on disk by
  :func:`fit_robot_capsules`) so that every collision-mesh triangle lies inside one capsule.
  The capsule distance is therefore never larger than the true mesh distance: capsule mode
  over-estimates the danger, never under-estimates it. :func:`min_capsule_distance` finds the
  closest (human capsule, robot capsule) pair of every frame exactly, with numpy: cheap
  float32 bounds of every pair prune all but a few pairs per frame, which are then evaluated
  in float64 (:func:`segment_distance`).
- **mesh mode** (:class:`MeshDistance`): the exact distance from the human capsules to the
  collision meshes, computed by coal, for validation and for users who want it.

A capsule is a segment ``[a, b]`` and a radius: the set of points at most ``radius_m`` from the
segment. A capsule with ``a == b`` is a sphere. All lengths are in metres; all points of one
call are in one frame (the robot base frame in the pipeline).

Closest points (capsule mode): for the closest pair, ``p_h`` and ``p_r`` are the closest points
of the two axis segments and ``u = (p_h - p_r) / |p_h - p_r|`` is the unit direction from the
robot axis towards the human axis. The reported points lie on the capsule *surfaces*:
``robot_point_m = p_r + r_r u`` and ``human_point_m = p_h - r_h u``. In penetration the two
surface points cross over, so use :attr:`ClosestPair.direction` (always ``u``), not the
difference of the points, as the worst-case direction.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import threading
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dra_report.errors import FrameNotFound, InputError, Problem

__all__ = [
    "CapsuleFit",
    "CapsuleSet",
    "ClosestPair",
    "MeshDistance",
    "cache_dir",
    "capsule_distance",
    "fit_capsules",
    "fit_robot_capsules",
    "min_capsule_distance",
    "robot_capsules",
    "segment_distance",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Version of the fitting algorithm; part of the cache key, bump it when the fit changes.
FIT_VERSION = 1
#: Vertex-to-segment distance accepted above the radius by the coverage check, in m.
COVERAGE_TOLERANCE_M = 1e-9
_CACHE_FORMAT = "dra_report.robot_capsules"
# A missing (NaN) capsule is moved this far away (m) so that it never wins and never prunes.
_FAR_M = 1.0e9
_EPS32 = float(np.finfo(np.float32).eps)
_TINY = float(np.finfo(np.float64).tiny)


def _readonly(x: ArrayLike, dtype: Any = np.float64) -> NDArray[Any]:
    arr = np.array(x, dtype=dtype, copy=True)
    arr.setflags(write=False)
    return arr


# ---------------------------------------------------------------------------------------------
# Capsule sets


@dataclass(frozen=True, eq=False)
class CapsuleSet:
    """K capsules as a struct of arrays, each attached to an owner (a link or a body part).

    Attributes:
        a: first end point of each axis segment, shape (K, 3), in m, in the owner's frame.
        b: second end point of each axis segment, shape (K, 3), in m (``a == b``: a sphere).
        radius_m: radius of each capsule, shape (K,), in m.
        owner: index into ``owner_names`` of each capsule's owner, shape (K,).
        owner_names: names of the owners (URDF link names for a robot).
        names: name of each capsule, e.g. ``upper_arm_link/1``.
    """

    a: FloatArray
    b: FloatArray
    radius_m: FloatArray
    owner: IntArray
    owner_names: tuple[str, ...]
    names: tuple[str, ...]

    def __post_init__(self) -> None:
        a = _readonly(self.a).reshape(-1, 3)
        b = _readonly(self.b).reshape(-1, 3)
        r = _readonly(self.radius_m).reshape(-1)
        owner = _readonly(self.owner, np.int64).reshape(-1)
        k = a.shape[0]
        if b.shape[0] != k or r.shape[0] != k or owner.shape[0] != k or len(self.names) != k:
            raise ValueError(
                f"CapsuleSet arrays disagree: a {a.shape}, b {b.shape}, radius_m {r.shape}, "
                f"owner {owner.shape}, {len(self.names)} names"
            )
        if k and (owner.min() < 0 or owner.max() >= len(self.owner_names)):
            raise ValueError("CapsuleSet.owner indexes outside owner_names")
        if np.any(r < 0) or not np.all(np.isfinite(a) & np.isfinite(b)):
            raise ValueError("CapsuleSet needs finite end points and non-negative radii")
        for name, value in (("a", a), ("b", b), ("radius_m", r), ("owner", owner)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "owner_names", tuple(self.owner_names))
        object.__setattr__(self, "names", tuple(self.names))

    def __len__(self) -> int:
        return int(self.radius_m.shape[0])

    @property
    def volume_m3(self) -> FloatArray:
        """Volume of each capsule in m^3, shape (K,)."""
        length = np.linalg.norm(self.b - self.a, axis=1)
        return np.pi * self.radius_m**2 * length + 4.0 / 3.0 * np.pi * self.radius_m**3

    def owned_by(self, owner_name: str) -> IntArray:
        """Indices of the capsules of one owner (empty if it has none)."""
        if owner_name not in self.owner_names:
            return np.zeros(0, dtype=np.int64)
        return np.flatnonzero(self.owner == self.owner_names.index(owner_name))

    @staticmethod
    def concatenate(sets: Sequence[CapsuleSet]) -> CapsuleSet:
        """Join capsule sets; owners with the same name are merged, in first-seen order."""
        owner_names: list[str] = []
        for s in sets:
            owner_names += [n for n in s.owner_names if n not in owner_names]
        if not sets:
            return CapsuleSet(
                np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64), (), ()
            )
        owner = [
            np.array([owner_names.index(s.owner_names[o]) for o in s.owner], dtype=np.int64)
            for s in sets
        ]
        return CapsuleSet(
            a=np.concatenate([s.a for s in sets]),
            b=np.concatenate([s.b for s in sets]),
            radius_m=np.concatenate([s.radius_m for s in sets]),
            owner=np.concatenate(owner),
            owner_names=tuple(owner_names),
            names=tuple(n for s in sets for n in s.names),
        )

    def posed(
        self,
        rotation: ArrayLike,
        translation_m: ArrayLike,
        link_names: Sequence[str],
    ) -> tuple[FloatArray, FloatArray]:
        """End points of every capsule in the base frame, for N poses of the owners' frames.

        Args:
            rotation: rotation of each link frame in the base frame, shape (N, L, 3, 3).
            translation_m: origin of each link frame in the base frame in m, shape (N, L, 3).
            link_names: the L link names the poses are given for, in order.

        Returns:
            ``(a, b)``, each of shape (N, K, 3), in m, in the base frame.

        Raises:
            FrameNotFound: an owner of these capsules is not among ``link_names``.
        """
        rot = np.asarray(rotation, dtype=np.float64)
        pos = np.asarray(translation_m, dtype=np.float64)
        if rot.ndim != 4 or rot.shape[2:] != (3, 3) or pos.shape != (*rot.shape[:2], 3):
            raise ValueError(
                f"poses must be rotation (N, L, 3, 3) and translation_m (N, L, 3); got "
                f"{rot.shape} and {pos.shape}"
            )
        names = list(link_names)
        if len(names) != rot.shape[1]:
            raise ValueError(f"{len(names)} link names for {rot.shape[1]} poses")
        index = []
        for owner in self.owner_names:
            if owner not in names:
                raise FrameNotFound(None, "link_names", owner, names, what="link")
            index.append(names.index(owner))
        link = np.asarray(index, dtype=np.int64)[self.owner]
        r = rot[:, link]  # (N, K, 3, 3)
        p = pos[:, link]
        a = np.einsum("nkij,kj->nki", r, self.a) + p
        b = np.einsum("nkij,kj->nki", r, self.b) + p
        return a, b

    def to_json(self) -> dict[str, Any]:
        """Plain-data form (lists of floats), the inverse of :meth:`from_json`."""
        return {
            "owner_names": list(self.owner_names),
            "capsules": [
                {
                    "name": self.names[k],
                    "owner": self.owner_names[int(self.owner[k])],
                    "a_m": [float(x) for x in self.a[k]],
                    "b_m": [float(x) for x in self.b[k]],
                    "radius_m": float(self.radius_m[k]),
                }
                for k in range(len(self))
            ],
        }

    @staticmethod
    def from_json(data: Mapping[str, Any]) -> CapsuleSet:
        """Rebuild a capsule set from :meth:`to_json` output.

        Raises:
            KeyError, TypeError, ValueError: the data is not a capsule set.
        """
        owner_names = [str(n) for n in data["owner_names"]]
        caps = data["capsules"]
        return CapsuleSet(
            a=np.array([c["a_m"] for c in caps], dtype=np.float64).reshape(-1, 3),
            b=np.array([c["b_m"] for c in caps], dtype=np.float64).reshape(-1, 3),
            radius_m=np.array([c["radius_m"] for c in caps], dtype=np.float64),
            owner=np.array([owner_names.index(c["owner"]) for c in caps], dtype=np.int64),
            owner_names=tuple(owner_names),
            names=tuple(str(c["name"]) for c in caps),
        )


# ---------------------------------------------------------------------------------------------
# Segment-segment distance


def _segment_core(
    r: Sequence[NDArray[Any]],
    d1: Sequence[NDArray[Any]],
    d2: Sequence[NDArray[Any]],
    a: NDArray[Any],
    e: NDArray[Any],
) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any]]:
    """Clamped closest points of segments ``P(s) = p0 + s d1`` and ``Q(t) = q0 + t d2``.

    Ericson, Real-Time Collision Detection (2005), section 5.1.9, in branch-free form: the
    line-line parameter ``s``, then ``t`` closest to ``P(s)`` clamped to [0, 1], then ``s``
    closest to ``Q(t)`` clamped to [0, 1] (this gives Ericson's result in each of his branches).
    Where the segments are nearly parallel, ``s`` from the line-line formula is meaningless and
    Ericson's ``s = 0`` is only right for exactly parallel segments; there the minimum of the
    convex squared distance over the square [0, 1]^2 lies on one of its edges (up to a
    negligible amount), so the four edge minima are evaluated as well and the smallest is kept.
    Exactly point-like segments need no such care.

    Args:
        r: ``p0 - q0`` as x, y, z component arrays (1-D).
        d1: ``p1 - p0`` as components.
        d2: ``q1 - q0`` as components.
        a: ``|d1|^2``.
        e: ``|d2|^2``.

    Returns:
        ``(distance, s, t)``.
    """
    b = d1[0] * d2[0]
    b += d1[1] * d2[1]
    b += d1[2] * d2[2]
    c = d1[0] * r[0]
    c += d1[1] * r[1]
    c += d1[2] * r[2]
    f = d2[0] * r[0]
    f += d2[1] * r[1]
    f += d2[2] * r[2]
    denom = a * e
    # Above this, s from the formula has a relative error below ~1e-10.
    threshold = denom * 1e-6
    denom -= b * b
    general = denom > threshold
    num = b * f
    num -= c * e
    s = np.zeros_like(num)
    np.divide(num, denom, out=s, where=general)
    _clamp01(s)
    inv_e = 1.0 / np.maximum(e, _TINY)
    inv_a = 1.0 / np.maximum(a, _TINY)
    t = b * s
    t += f
    t *= inv_e
    _clamp01(t)
    np.multiply(b, t, out=s)
    s -= c
    s *= inv_a
    _clamp01(s)
    dist2 = _dist2(r, d1, d2, s, t)
    # Exactly point-like segments (a or e = 0) are already exact: then b = c = 0 or b = f = 0.
    special = np.flatnonzero(~general & (a * e > 0))
    if special.size:
        sub = (special,)
        r_, d1_, d2_ = ([x[sub] for x in v] for v in (r, d1, d2))
        b_, c_, f_ = b[sub], c[sub], f[sub]
        zero, one = np.zeros(special.size), np.ones(special.size)
        edges = [  # (s, t) minimising over each edge of the square
            (zero, np.clip(f_ * inv_e[sub], 0, 1)),
            (one, np.clip((b_ + f_) * inv_e[sub], 0, 1)),
            (np.clip(-c_ * inv_a[sub], 0, 1), zero),
            (np.clip((b_ - c_) * inv_a[sub], 0, 1), one),
        ]
        for s_edge, t_edge in edges:
            d2_edge = _dist2(r_, d1_, d2_, s_edge, t_edge)
            better = d2_edge < dist2[sub]
            idx = special[better]
            dist2[idx], s[idx], t[idx] = d2_edge[better], s_edge[better], t_edge[better]
    return np.sqrt(dist2, out=dist2), s, t


def _dist2(
    r: Sequence[NDArray[Any]],
    d1: Sequence[NDArray[Any]],
    d2: Sequence[NDArray[Any]],
    s: NDArray[Any],
    t: NDArray[Any],
) -> NDArray[Any]:
    """Squared distance between ``P(s)`` and ``Q(t)``."""
    terms = []
    for i in range(3):
        w = s * d1[i]
        w += r[i]
        w -= t * d2[i]
        w *= w
        terms.append(w)
    terms[0] += terms[1]
    terms[0] += terms[2]
    return terms[0]


def _clamp01(x: NDArray[Any]) -> None:
    np.clip(x, 0.0, 1.0, out=x)


def segment_distance(
    p0: ArrayLike, p1: ArrayLike, q0: ArrayLike, q1: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Distance between segments ``[p0, p1]`` and ``[q0, q1]``, broadcasting over leading dims.

    Args:
        p0: first end of segment P, shape (..., 3), in m.
        p1: second end of segment P, shape (..., 3), in m.
        q0: first end of segment Q, shape (..., 3), in m.
        q1: second end of segment Q, shape (..., 3), in m.

    Returns:
        ``(distance_m, s, t)``, each of the broadcast shape without the last axis: the distance
        in m between the closest points ``p0 + s (p1 - p0)`` and ``q0 + t (q1 - q0)``, with
        ``s, t`` in [0, 1]. Parallel and point-like (zero-length) segments are handled.
    """
    arrays = np.broadcast_arrays(*(np.asarray(x, dtype=np.float64) for x in (p0, p1, q0, q1)))
    if arrays[0].shape[-1:] != (3,):
        raise ValueError(f"segment end points need a last axis of 3, got {arrays[0].shape}")
    shape = arrays[0].shape[:-1]
    p0_, p1_, q0_, q1_ = (x.reshape(-1, 3).T for x in arrays)
    d1 = p1_ - p0_
    d2 = q1_ - q0_
    with np.errstate(invalid="ignore", divide="ignore"):
        dist, s, t = _segment_core(p0_ - q0_, d1, d2, (d1 * d1).sum(axis=0), (d2 * d2).sum(axis=0))
    return dist.reshape(shape), s.reshape(shape), t.reshape(shape)


def capsule_distance(
    p0: ArrayLike,
    p1: ArrayLike,
    radius_p_m: ArrayLike,
    q0: ArrayLike,
    q1: ArrayLike,
    radius_q_m: ArrayLike,
) -> FloatArray:
    """Surface-to-surface distance of capsules, broadcasting like :func:`segment_distance`.

    Args:
        p0: first axis end of capsule P, shape (..., 3), in m.
        p1: second axis end of capsule P, shape (..., 3), in m.
        radius_p_m: radius of capsule P in m, shape broadcastable to (...).
        q0: first axis end of capsule Q, shape (..., 3), in m.
        q1: second axis end of capsule Q, shape (..., 3), in m.
        radius_q_m: radius of capsule Q in m, shape broadcastable to (...).

    Returns:
        The segment distance minus both radii, in m; negative means penetration (not clamped).
    """
    dist, _, _ = segment_distance(p0, p1, q0, q1)
    return np.asarray(dist - np.asarray(radius_p_m) - np.asarray(radius_q_m))


# ---------------------------------------------------------------------------------------------
# Per-frame minimum over capsule pairs


@dataclass(frozen=True, eq=False)
class ClosestPair:
    """The closest (human, robot) pair of every frame.

    Attributes:
        distance_m: signed surface-to-surface distance in m, shape (N,); negative means
            penetration (the caller clamps); NaN when the frame has no valid human capsule.
        human_index: index of the closest human capsule, shape (N,); -1 when none.
        robot_index: index of the closest robot capsule (capsule mode) or collision geometry
            (mesh mode), shape (N,); -1 when none.
        human_point_m: closest point on the human capsule's surface in m, shape (N, 3).
        robot_point_m: closest point on the robot's surface in m, shape (N, 3); the point
            whose velocity the speed indicator uses.
        direction: unit vector from the robot towards the human, shape (N, 3): from the robot
            axis point to the human axis point in capsule mode, the contact normal in mesh
            mode; it keeps its sense in penetration. NaN when undefined (axes intersect).
    """

    distance_m: FloatArray
    human_index: IntArray
    robot_index: IntArray
    human_point_m: FloatArray
    robot_point_m: FloatArray
    direction: FloatArray

    def __post_init__(self) -> None:
        for name in ("distance_m", "human_point_m", "robot_point_m", "direction"):
            getattr(self, name).setflags(write=False)
        self.human_index.setflags(write=False)
        self.robot_index.setflags(write=False)


def _check_capsule_arrays(
    a: ArrayLike, b: ArrayLike, r: ArrayLike, what: str
) -> tuple[FloatArray, FloatArray, FloatArray]:
    a_arr = np.ascontiguousarray(a, dtype=np.float64)
    b_arr = np.ascontiguousarray(b, dtype=np.float64)
    r_arr = np.asarray(r, dtype=np.float64).reshape(-1)
    if a_arr.ndim != 3 or a_arr.shape[2] != 3 or b_arr.shape != a_arr.shape:
        raise ValueError(
            f"{what}_a and {what}_b must be (N, K, 3); got {a_arr.shape}, {b_arr.shape}"
        )
    if r_arr.shape != (a_arr.shape[1],):
        raise ValueError(f"{what}_r must be ({a_arr.shape[1]},), got {r_arr.shape}")
    return a_arr, b_arr, r_arr


class _Workspace:
    """Work arrays of one thread, reused from chunk to chunk.

    Fresh arrays of this size come from the operating system and cost a page fault per 4 kB
    on first touch; reusing them is several times faster.
    """

    def __init__(self) -> None:
        self._arrays: dict[str, NDArray[Any]] = {}

    def get(self, name: str, shape: tuple[int, ...], dtype: Any) -> NDArray[Any]:
        size = math.prod(shape)
        arr = self._arrays.get(name)
        if arr is None or arr.size < size or arr.dtype != np.dtype(dtype):
            arr = np.empty(size, dtype=dtype)
            self._arrays[name] = arr
        return arr[:size].reshape(shape)


@dataclass
class _Side:
    """Bounding data of one side's capsules in a chunk, float32, frames last.

    Attributes:
        centre: sphere centres (3, K, C) in m; a capsule with NaN coordinates is far away.
        half_vec: ``(b - a) / 2`` (3, K, C) in m (NaN for a missing capsule).
        half: axis half-lengths (K, C) in m; 0 for a missing capsule.
        scale: largest absolute coordinate of a valid centre, in m.
    """

    centre: NDArray[np.float32]
    half_vec: NDArray[np.float32]
    half: NDArray[np.float32]
    scale: float


def _side(a: FloatArray, b: FloatArray, ws: _Workspace, tag: str) -> _Side:
    n_c, n_k = a.shape[:2]
    centre = ws.get(tag + "c", (3, n_k, n_c), np.float32)
    half_vec = ws.get(tag + "v", (3, n_k, n_c), np.float32)
    np.copyto(centre, a.transpose(2, 1, 0), casting="same_kind")
    np.copyto(half_vec, b.transpose(2, 1, 0), casting="same_kind")
    half_vec -= centre
    half_vec *= 0.5
    centre += half_vec
    half = half_vec[0] * half_vec[0]
    half += half_vec[1] * half_vec[1]
    half += half_vec[2] * half_vec[2]
    np.sqrt(half, out=half)
    bad = np.isnan(half)
    any_bad = bool(bad.any())
    if any_bad:
        centre[:, bad] = 0.0
        half[bad] = 0.0
    scale = float(max(centre.max(), -centre.min()))
    if any_bad:
        centre[:, bad] = _FAR_M
    return _Side(centre, half_vec, half, scale)


@dataclass
class _Pairs:
    """Exactly evaluated pairs: indices, distance (m), axis distance (m), parameters s, t."""

    h: IntArray
    r: IntArray
    c: IntArray
    distance_m: FloatArray
    axis_m: FloatArray
    s: FloatArray
    t: FloatArray


def _pair_indices(flat: IntArray, shape: tuple[int, int, int]) -> tuple[IntArray, ...]:
    """Pair (``h * R + r``), human, robot and frame indices of flat indices into (H, R, C)."""
    n_h, n_r, n_c = shape
    if n_c & (n_c - 1) == 0:  # power of two: shifts instead of integer division
        pair, c = flat >> (n_c.bit_length() - 1), flat & (n_c - 1)
    else:
        pair, c = np.divmod(flat, n_c)
    h = np.repeat(np.arange(n_h), n_r).take(pair)
    return pair, h, np.tile(np.arange(n_r), n_h).take(pair), c


def _segment_bounds(
    pair: IntArray,
    h: IntArray,
    r: IntArray,
    c: IntArray,
    hum: _Side,
    rob: _Side,
    radii: NDArray[np.float32],
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Tighter bounds of the capsule distances of some pairs, from sphere-segment distances.

    With ``dA`` the distance of the human centre to the robot axis and ``dB`` that of the robot
    centre to the human axis: ``min(dA, dB) - radii`` is an upper bound (both are distances
    between axis points) and ``max(dA - half_h, dB - half_r) - radii`` a lower bound (every
    point of an axis is within its half-length of its centre).

    Returns:
        ``(lower, upper)`` in m, float32.
    """
    n_c = hum.half.shape[1]
    ih = h * n_c + c
    ir = r * n_c + c
    w = hum.centre.reshape(3, -1).take(ih, axis=1)
    w -= rob.centre.reshape(3, -1).take(ir, axis=1)
    bounds = []
    for side, index in ((rob, ir), (hum, ih)):
        # |w - tau u| with tau = clamp(w . u / |u|^2, -1, 1): for the robot axis, the distance
        # of the human centre to it; for the human axis (w reversed), that of the robot centre.
        u = side.half_vec.reshape(3, -1).take(index, axis=1)
        half = side.half.reshape(-1).take(index)
        tau = w[0] * u[0]
        tau += w[1] * u[1]
        tau += w[2] * u[2]
        tau /= half * half + np.float32(1e-30)  # 0 for a sphere
        np.clip(tau, -1.0, 1.0, out=tau)
        u *= -tau
        u += w
        dist = u[0] * u[0]
        dist += u[1] * u[1]
        dist += u[2] * u[2]
        np.sqrt(dist, out=dist)
        bounds.append((dist, half))
    (d_a, half_r), (d_b, half_h) = bounds  # each with the half-length of the axis used
    radii_pair = radii.reshape(-1).take(pair)
    upper = np.minimum(d_a, d_b)
    upper -= radii_pair
    lower = np.maximum(d_a - half_h, d_b - half_r)
    lower -= radii_pair
    return lower, upper


def _exact_pairs(
    h: IntArray,
    r: IntArray,
    c: IntArray,
    ends: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    hr: FloatArray,
    rr: FloatArray,
) -> _Pairs:
    """Exact float64 capsule distances of pairs; NaN for a pair with a missing capsule.

    ``ends`` are the chunk's ``(human_a, human_b, robot_a, robot_b)``.
    """
    ha, hb, ra, rb = ends
    n_h, n_r = ha.shape[1], ra.shape[1]
    ih = c * n_h + h
    ir = c * n_r + r
    p0 = ha.reshape(-1, 3).take(ih, axis=0).T
    q0 = ra.reshape(-1, 3).take(ir, axis=0).T
    d1 = hb.reshape(-1, 3).take(ih, axis=0).T - p0
    d2 = rb.reshape(-1, 3).take(ir, axis=0).T - q0
    a = d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]
    e = d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2]
    with np.errstate(invalid="ignore", divide="ignore"):
        axis, s, t = _segment_core(p0 - q0, d1, d2, a, e)
    d = axis - hr.take(h)
    d -= rr.take(r)
    return _Pairs(h, r, c, d, axis, s, t)


def _min_chunk(
    ha: FloatArray,
    hb: FloatArray,
    hr: FloatArray,
    ra: FloatArray,
    rb: FloatArray,
    rr: FloatArray,
    ws: _Workspace,
) -> tuple[FloatArray, IntArray, IntArray, FloatArray, FloatArray, FloatArray]:
    """Closest pair of C frames (``ha`` etc. of shape (C, H, 3) and (C, R, 3)).

    Three stages, each keeping only the pairs whose lower bound is not above the smallest
    upper bound of their frame (so the closest pair always survives):

    1. every pair, in float32, laid out (H, R, C) so that numpy's inner loops run over frames:
       the distance ``D`` of the two capsules' centres minus both radii bounds the capsule
       distance from above (the centres are points of the axes); minus also both half-lengths
       (bounding spheres) it bounds it from below;
    2. the survivors (about 20 of 372 pairs per frame for a person next to a UR10), in float32:
       the tighter sphere-segment bounds of :func:`_segment_bounds`;
    3. the survivors (about 5 per frame), exactly in float64.

    The float32 bounds are widened by a margin far above their rounding error.
    """
    n_frames, n_h = ha.shape[:2]
    n_r = ra.shape[1]
    hum = _side(ha, hb, ws, "h")
    rob = _side(ra, rb, ws, "r")
    hc, rc = hum.centre, rob.centre
    shape = (n_h, n_r, n_frames)
    lower = ws.get("lower", shape, np.float32)
    tmp = ws.get("tmp", shape, np.float32)
    mask = ws.get("mask", shape, np.bool_)
    np.subtract(hc[0][:, None, :], rc[0][None, :, :], out=lower)
    np.multiply(lower, lower, out=lower)
    for i in (1, 2):
        np.subtract(hc[i][:, None, :], rc[i][None, :, :], out=tmp)
        np.multiply(tmp, tmp, out=tmp)
        np.add(lower, tmp, out=lower)
    np.sqrt(lower, out=lower)  # centre distance
    radii = (hr[:, None] + rr[None, :]).astype(np.float32)
    lower -= radii[:, :, None]  # upper bound
    threshold = lower.min(axis=(0, 1))
    np.add(hum.half[:, None, :], rob.half[None, :, :], out=tmp)
    lower -= tmp  # lower bound
    # Room for the float32 rounding of the centres and distances, with plenty to spare.
    margin = np.float32(64.0 * _EPS32 * (1.0 + hum.scale + rob.scale))
    threshold += margin
    pair, h, r, c = _pair_indices(np.flatnonzero(np.less_equal(lower, threshold, out=mask)), shape)
    # Second filter on the candidates: sphere-segment bounds.
    lower2, upper2 = _segment_bounds(pair, h, r, c, hum, rob, radii)
    threshold2 = np.full(n_frames, np.inf, dtype=np.float32)
    np.fmin.at(threshold2, c, upper2)
    threshold2 += margin
    keep = np.flatnonzero(lower2 <= threshold2.take(c))
    pairs = _exact_pairs(h.take(keep), r.take(keep), c.take(keep), (ha, hb, ra, rb), hr, rr)
    h, r, c, d = pairs.h, pairs.r, pairs.c, pairs.distance_m
    axis, s, t = pairs.axis_m, pairs.s, pairs.t
    best = np.full(n_frames, np.inf)
    np.fmin.at(best, c, d)

    winner = np.full(n_frames, -1, dtype=np.int64)
    is_best = np.flatnonzero(d == best[c])  # NaN and inf never equal a finite best
    winner[c[is_best]] = is_best  # ties: any of the equal pairs
    frames = np.flatnonzero(winner >= 0)
    win = winner[frames]

    distance = np.full(n_frames, np.nan)
    human_index = np.full(n_frames, -1, dtype=np.int64)
    robot_index = np.full(n_frames, -1, dtype=np.int64)
    human_point = np.full((n_frames, 3), np.nan)
    robot_point = np.full((n_frames, 3), np.nan)
    direction = np.full((n_frames, 3), np.nan)
    hw, rw, cw = h[win], r[win], c[win]
    distance[frames] = d[win]
    human_index[frames] = hw
    robot_index[frames] = rw
    ph = ha[cw, hw] + s[win, None] * (hb[cw, hw] - ha[cw, hw])
    pr = ra[cw, rw] + t[win, None] * (rb[cw, rw] - ra[cw, rw])
    axis_m = axis[win, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        u = (ph - pr) / axis_m
    direction[frames] = u
    # Where the axes meet the direction is undefined: report the axis points themselves.
    u_safe = np.where(axis_m > 0, u, 0.0)
    human_point[frames] = ph - hr[hw, None] * u_safe
    robot_point[frames] = pr + rr[rw, None] * u_safe
    return distance, human_index, robot_index, human_point, robot_point, direction


def min_capsule_distance(
    human_a: ArrayLike,
    human_b: ArrayLike,
    human_r: ArrayLike,
    robot_a: ArrayLike,
    robot_b: ArrayLike,
    robot_r: ArrayLike,
    *,
    chunk_frames: int | None = None,
    workers: int = 1,
) -> ClosestPair:
    """The closest (human capsule, robot capsule) pair of every frame, exactly.

    The pair distances are pruned with bounding spheres in float32, then the candidate pairs
    are evaluated exactly in float64 (see :func:`_min_chunk`); the result is the same as a
    float64 evaluation of every pair. See the module docstring for the returned points.

    Args:
        human_a: first axis end of each human capsule per frame, shape (N, H, 3), in m; NaN
            coordinates (missing keypoints) make that capsule be ignored in that frame.
        human_b: second axis end of each human capsule, shape (N, H, 3), in m.
        human_r: radius of each human capsule in m, shape (H,).
        robot_a: first axis end of each robot capsule per frame, shape (N, R, 3), in m.
        robot_b: second axis end of each robot capsule, shape (N, R, 3), in m.
        robot_r: radius of each robot capsule in m, shape (R,).
        chunk_frames: frames evaluated together; default: a power of two that keeps the
            (H, R, frames) work arrays near 2 MB.
        workers: threads; numpy releases the GIL in its loops, so 2 threads use 2 cores.

    Returns:
        The closest pair of every frame; a frame without any valid human capsule has NaN
        distance and points and index -1.
    """
    ha, hb, hr = _check_capsule_arrays(human_a, human_b, human_r, "human")
    ra, rb, rr = _check_capsule_arrays(robot_a, robot_b, robot_r, "robot")
    n = ha.shape[0]
    if ra.shape[0] != n:
        raise ValueError(f"{n} frames of human capsules but {ra.shape[0]} of robot capsules")
    distance = np.full(n, np.nan)
    human_index = np.full(n, -1, dtype=np.int64)
    robot_index = np.full(n, -1, dtype=np.int64)
    points_h = np.full((n, 3), np.nan)
    points_r = np.full((n, 3), np.nan)
    direction = np.full((n, 3), np.nan)
    if n and ha.shape[1] and ra.shape[1]:
        if chunk_frames is None:
            pairs = ha.shape[1] * ra.shape[1]
            step = 1 << max(4, min(12, (2**19 // pairs).bit_length() - 1))
        else:
            step = max(1, int(chunk_frames))
        local = threading.local()

        def run(start: int) -> None:
            if not hasattr(local, "ws"):
                local.ws = _Workspace()
            sl = slice(start, min(n, start + step))
            out = _min_chunk(ha[sl], hb[sl], hr, ra[sl], rb[sl], rr, local.ws)
            distance[sl], human_index[sl], robot_index[sl] = out[0], out[1], out[2]
            points_h[sl], points_r[sl], direction[sl] = out[3], out[4], out[5]

        starts = range(0, n, step)
        if workers > 1 and len(starts) > 1:
            with ThreadPoolExecutor(max_workers=workers) as pool:
                list(pool.map(run, starts))
        else:
            for start in starts:
                run(start)
    return ClosestPair(distance, human_index, robot_index, points_h, points_r, direction)


# ---------------------------------------------------------------------------------------------
# Conservative capsule fitting


def _principal_axes(points: FloatArray) -> FloatArray:
    """Principal axes of a point set as rows, largest spread first, with a fixed sign."""
    centred = points - points.mean(axis=0)
    _, vecs = np.linalg.eigh(centred.T @ centred)
    axes = vecs[:, ::-1].T.copy()
    for axis in axes:
        if axis[np.argmax(np.abs(axis))] < 0:
            axis *= -1.0
    return axes


def _perpendicular_basis(e: FloatArray) -> tuple[FloatArray, FloatArray]:
    helper = np.eye(3)[int(np.argmin(np.abs(e)))]
    u = np.cross(e, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(e, u)


def _capsule_on_line(t: FloatArray, rho2: FloatArray) -> tuple[float, float, float, float]:
    """Smallest-volume capsule on a given axis line that contains the points.

    Args:
        t: coordinate of each point along the line, in m.
        rho2: squared distance of each point from the line, in m^2.

    Returns:
        ``(volume_m3, radius_m, t0, t1)``: the segment is ``[t0, t1]`` on the line. A point at
        ``(t_i, rho_i)`` is inside iff ``rho_i <= r`` and ``t0 <= t_i + s_i``,
        ``t1 >= t_i - s_i`` with ``s_i = sqrt(r^2 - rho_i^2)``; so for a radius ``r`` the
        shortest segment is ``[min(t + s), max(t - s)]``, and ``r`` is searched on a grid.
    """
    r_lo = math.sqrt(float(rho2.max()))
    mid = 0.5 * (float(t.min()) + float(t.max()))
    r_hi = math.sqrt(float((rho2 + (t - mid) ** 2).max()))  # a sphere at mid holds all
    lo, hi = r_lo, max(r_hi, r_lo)
    best = (math.inf, r_hi, mid, mid)
    for _ in range(3):
        radii = np.linspace(lo, hi, 33)
        s = np.sqrt(np.maximum(radii[:, None] ** 2 - rho2[None, :], 0.0))
        t0 = (t[None, :] + s).min(axis=1)
        t1 = (t[None, :] - s).max(axis=1)
        length = np.maximum(t1 - t0, 0.0)
        volume = np.pi * radii**2 * length + 4.0 / 3.0 * np.pi * radii**3
        k = int(np.argmin(volume))
        if volume[k] < best[0]:
            if t1[k] >= t0[k]:
                best = (float(volume[k]), float(radii[k]), float(t0[k]), float(t1[k]))
            else:  # any centre in [t1, t0] works: a sphere
                centre = 0.5 * float(t0[k] + t1[k])
                best = (float(volume[k]), float(radii[k]), centre, centre)
        step = (hi - lo) / 32.0
        lo, hi = max(r_lo, float(radii[k]) - step), min(hi, float(radii[k]) + step)
    return best


@dataclass(frozen=True)
class _Fit:
    volume_m3: float
    a: FloatArray
    b: FloatArray
    radius_m: float


def _fit_line(points: FloatArray, origin: FloatArray, e: FloatArray) -> _Fit:
    w = points - origin
    t = w @ e
    rho2 = np.maximum((w * w).sum(axis=1) - t * t, 0.0)
    volume, r, t0, t1 = _capsule_on_line(t, rho2)
    return _Fit(volume, origin + t0 * e, origin + t1 * e, r)


def _fit_axis(points: FloatArray, e: FloatArray) -> _Fit:
    # The axis line starts through the middle of the points' extent seen along the axis (as
    # good a start as the smallest enclosing circle here, and much cheaper); the pattern search
    # in _fit_single moves it.
    u, v = _perpendicular_basis(e)
    xy = np.stack([points @ u, points @ v], axis=1)
    centre = 0.5 * (xy.min(axis=0) + xy.max(axis=0))
    return _fit_line(points, centre[0] * u + centre[1] * v, e)


def _fit_single(points: FloatArray, refine: bool) -> _Fit:
    """One capsule around the points: best principal axis, then a local pattern search."""
    fits = [(_fit_axis(points, e), e) for e in _principal_axes(points)]
    best, e0 = min(fits, key=lambda fe: fe[0].volume_m3)
    if not refine or points.shape[0] < 2:
        return best
    u0, v0 = _perpendicular_basis(e0)
    origin0 = best.a - ((best.a - points.mean(axis=0)) @ e0) * e0

    def evaluate(x: FloatArray) -> _Fit:
        e = e0 + x[0] * u0 + x[1] * v0
        return _fit_line(points, origin0 + x[2] * u0 + x[3] * v0, e / np.linalg.norm(e))

    x = np.zeros(4)
    step = np.array([0.1, 0.1, 0.1 * best.radius_m, 0.1 * best.radius_m])
    while step[0] > 1e-4:
        improved = False
        for i in range(4):
            for sign in (1.0, -1.0):
                trial = x.copy()
                trial[i] += sign * step[i]
                fit = evaluate(trial)
                if fit.volume_m3 < best.volume_m3 * (1 - 1e-9):
                    best, x, improved = fit, trial, True
                    break
        if not improved:
            step *= 0.5
    return best


def _cover(points: FloatArray, fit: _Fit) -> _Fit:
    """Grow the radius until every point is inside (the grid search rounds)."""
    if points.shape[0] == 0:
        return fit
    d, _, _ = segment_distance(points, points, fit.a, fit.b)
    excess = float(d.max()) - fit.radius_m
    if excess <= 0:
        return fit
    r = fit.radius_m + excess + 1e-12
    length = float(np.linalg.norm(fit.b - fit.a))
    return _Fit(np.pi * r * r * length + 4 / 3 * np.pi * r**3, fit.a, fit.b, r)


def _best_splits(
    points: FloatArray, piece: IntArray, max_parts: int
) -> list[tuple[float, list[IntArray]]]:
    """Best cuts of a piece (rows of vertex indices) into 2 and 3 parts along its main axis.

    Cuts are placed at deciles of the elements' centroids along the piece's principal axis.
    Three parts are tried directly because a link with a housing at each end (a dumbbell) is
    not helped by any single cut, only by two.

    Returns:
        ``(volume_m3, parts)`` of the best cut into each number of parts up to ``max_parts``.
    """
    axis = _principal_axes(points[np.unique(piece)])[0]
    centroid = points[piece].mean(axis=1) @ axis
    bounds = np.quantile(centroid, np.linspace(0.0, 1.0, 11))
    bounds[0], bounds[-1] = -np.inf, np.inf
    cache: dict[tuple[int, int], tuple[float, IntArray]] = {}

    def part(i: int, j: int) -> tuple[float, IntArray]:
        if (i, j) not in cache:
            rows = piece[(centroid > bounds[i]) & (centroid <= bounds[j])]
            vol = _fit_single(points[np.unique(rows)], refine=False).volume_m3 if rows.size else 0
            cache[i, j] = (vol, rows)
        return cache[i, j]

    options: list[tuple[float, list[IntArray]]] = []
    for n_parts in range(2, min(3, max_parts) + 1):
        best: tuple[float, list[IntArray]] | None = None
        cuts = (
            [(k,) for k in range(1, 10)]
            if n_parts == 2
            else [(i, j) for i in range(1, 10) for j in range(i + 1, 10)]
        )
        for cut in cuts:
            edges = (0, *cut, 10)
            parts = [part(edges[k], edges[k + 1]) for k in range(n_parts)]
            if any(rows.size == 0 for _, rows in parts):
                continue
            vol = sum(v for v, _ in parts)
            if best is None or vol < best[0]:
                best = (vol, [rows for _, rows in parts])
        if best is not None:
            options.append(best)
    return options


def fit_capsules(
    vertices: ArrayLike,
    *,
    triangles: ArrayLike | None = None,
    max_capsules: int = 3,
    split_gain: float = 0.1,
    owner: str = "mesh",
) -> CapsuleSet:
    """Fit conservative capsules to a mesh, in the mesh's own frame.

    Every vertex lies inside a capsule (within :data:`COVERAGE_TOLERANCE_M`). One capsule is
    fitted per piece: the axis direction and the axis line's position start from the best
    principal axis through the middle of the points' extent and are refined by a pattern
    search; for each axis line the radius and the segment end points minimise the volume. The mesh
    is cut into up to ``max_capsules`` pieces: a piece is cut in two or three along its
    principal axis while that lowers the total volume by at least ``split_gain`` of it per
    added capsule. Deterministic.

    With ``triangles`` the pieces are made of whole triangles, so every triangle lies inside
    one (convex) capsule and the capsules cover the whole surface, not only the vertices. Without
    triangles only the vertices are guaranteed to be covered when there is more than one piece;
    a single capsule always covers the convex hull of the vertices.

    Args:
        vertices: mesh vertices, shape (M, 3), in m.
        triangles: vertex indices of each triangle, shape (T, 3), or None.
        max_capsules: most capsules to use.
        split_gain: smallest relative volume reduction (0..1) that justifies one more capsule.
        owner: owner name given to the capsules.

    Returns:
        The capsules, named ``OWNER/0``, ``OWNER/1``, ... in order along the first cut's axis.
    """
    points = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    if points.shape[0] == 0 or not np.all(np.isfinite(points)):
        raise ValueError("fit_capsules needs at least one vertex, all finite")
    if triangles is not None:
        elements = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
        if elements.size and (elements.min() < 0 or elements.max() >= points.shape[0]):
            raise ValueError("fit_capsules: a triangle refers to a vertex that does not exist")
        # Vertices used by no triangle are still covered: they join as one-vertex elements.
        unused = np.setdiff1d(np.arange(points.shape[0]), elements)
        elements = np.concatenate([elements, np.repeat(unused[:, None], 3, axis=1)])
    else:
        elements = np.repeat(np.arange(points.shape[0])[:, None], 3, axis=1)
    pieces = [elements]
    vols = [_fit_single(points, refine=False).volume_m3]
    while len(pieces) < max_capsules:
        trials = []  # (gain per added capsule, piece, volumes, parts)
        for k, piece in enumerate(pieces):
            for vol, parts in _best_splits(points, piece, max_capsules - len(pieces) + 1):
                added = len(parts) - 1
                gain = vols[k] - vol
                if gain >= split_gain * sum(vols) * added:
                    trials.append((gain / added, k, parts))
        if not trials:
            break
        _, k, parts = max(trials, key=lambda trial: trial[0])
        pieces[k : k + 1] = parts
        vols[k : k + 1] = [
            _fit_single(points[np.unique(part)], refine=False).volume_m3 for part in parts
        ]
    fits = []
    for piece in pieces:
        subset = points[np.unique(piece)]
        fits.append(_cover(subset, _fit_single(subset, refine=True)))
    return CapsuleSet(
        a=np.array([f.a for f in fits]),
        b=np.array([f.b for f in fits]),
        radius_m=np.array([f.radius_m for f in fits]),
        owner=np.zeros(len(fits), dtype=np.int64),
        owner_names=(owner,),
        names=tuple(f"{owner}/{k}" for k in range(len(fits))),
    )


# ---------------------------------------------------------------------------------------------
# Robot capsules from a pinocchio GeometryModel


def _convex_hull(geom: Any) -> Any:
    """The convex hull of a collision mesh as a coal shape, or None.

    Its distance bounds the mesh distance from below. None for primitives, and when coal was
    built without qhull.
    """
    import coal

    if not isinstance(geom, coal.BVHModelBase):
        return None
    try:
        geom.buildConvexHull(False, "Qt")
    except Exception:  # coal without qhull: no hull, the pruning falls back to the capsules
        return None
    return geom.convex


def _geometry_points(geom: Any, n_circle: int = 32) -> tuple[FloatArray, IntArray | None]:
    """Points (in the geometry's frame, m) whose hull holds a coal collision geometry.

    Returns:
        ``(points, triangles)``; triangles only for meshes. A cylinder (or cone) is replaced by
        prisms over the polygon circumscribed about its circles, which contain it.

    Raises:
        TypeError: the geometry type is not supported.
    """
    import coal

    if isinstance(geom, coal.BVHModelBase):
        # pinocchio applies the URDF meshScale when it loads the mesh into coal.
        points = np.asarray(geom.vertices(), dtype=np.float64).reshape(-1, 3)
        tri = np.array(
            [[geom.tri_indices(i)[k] for k in range(3)] for i in range(geom.num_tris)],
            dtype=np.int64,
        ).reshape(-1, 3)
        return points, tri
    if isinstance(geom, coal.Box):
        half = np.asarray(geom.halfSide, dtype=np.float64)
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return corners * half, None
    if isinstance(geom, coal.Sphere):
        return np.zeros((1, 3)), None
    if isinstance(geom, coal.Capsule):
        h = float(geom.halfLength)
        return np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]), None
    if isinstance(geom, coal.Cylinder | coal.Cone):
        angle = 2 * np.pi * np.arange(n_circle) / n_circle
        rc = float(geom.radius) / math.cos(math.pi / n_circle)
        ring = np.stack([rc * np.cos(angle), rc * np.sin(angle)], axis=1)
        h = float(geom.halfLength)
        pts = [np.column_stack([ring, np.full(n_circle, z)]) for z in (-h, h)]
        return np.concatenate(pts), None
    if isinstance(geom, coal.ConvexBase):
        return np.asarray(geom.points(), dtype=np.float64).reshape(-1, 3), None
    raise TypeError(f"collision geometry of type {type(geom).__name__} is not supported")


def _geometry_radius(geom: Any) -> float:
    """Radius to add to the capsules fitted to :func:`_geometry_points` (spheres, capsules)."""
    import coal

    if isinstance(geom, coal.Sphere | coal.Capsule):
        return float(geom.radius)
    return 0.0


def _link_placements(geometry_model: Any, model: Any) -> list[tuple[str, FloatArray, FloatArray]]:
    """Link name and placement (rotation, translation in m) of each geometry in its link frame.

    pinocchio gives a GeometryObject's placement relative to its parent *joint*; the link
    (BODY frame) is itself placed relative to that joint, so the geometry in the link frame is
    ``frame.placement^-1 * geometry.placement``.
    """
    out = []
    for g in geometry_model.geometryObjects:
        frame = model.frames[g.parentFrame]
        placement = frame.placement.inverse() * g.placement
        out.append(
            (
                str(frame.name),
                np.array(placement.rotation, dtype=np.float64),
                np.array(placement.translation, dtype=np.float64),
            )
        )
    return out


def robot_capsules(
    geometry_model: Any,
    model: Any,
    *,
    max_capsules: int = 3,
    split_gain: float = 0.1,
    source: str | Path | None = None,
) -> CapsuleSet:
    """Fit conservative capsules to every collision geometry of a robot (no I/O, no cache).

    Args:
        geometry_model: pinocchio GeometryModel of the collision geometry.
        model: the pinocchio Model it belongs to (for the link frames).
        max_capsules: most capsules per mesh (primitives get one).
        split_gain: see :func:`fit_capsules`.
        source: file named in errors (the URDF).

    Returns:
        The capsules in the frames of their links (pinocchio BODY frames named like the URDF
        links), with owner = link name, named ``LINK/0``, ``LINK/1``, ... per link.

    Raises:
        InputError: a collision geometry has a type that cannot be fitted.
    """
    parts: list[CapsuleSet] = []
    count: dict[str, int] = {}
    problems = []
    for g, (link, rot, pos) in zip(
        geometry_model.geometryObjects, _link_placements(geometry_model, model), strict=True
    ):
        try:
            points, tri = _geometry_points(g.geometry)
        except TypeError as exc:
            problems.append(Problem(f"link {link}, collision {g.name}", f"{exc}; use a mesh"))
            continue
        fit = fit_capsules(
            points @ rot.T + pos,
            triangles=tri,
            max_capsules=max_capsules if tri is not None else 1,
            split_gain=split_gain,
            owner=link,
        )
        first = count.get(link, 0)
        count[link] = first + len(fit)
        parts.append(
            CapsuleSet(
                fit.a,
                fit.b,
                fit.radius_m + _geometry_radius(g.geometry),
                fit.owner,
                fit.owner_names,
                tuple(f"{link}/{first + k}" for k in range(len(fit))),
            )
        )
    if problems:
        raise InputError(source, problems)
    return CapsuleSet.concatenate(parts)


# ---------------------------------------------------------------------------------------------
# Fitting a URDF, with an on-disk cache


def cache_dir() -> Path:
    """Folder of dra_report's caches: ``$DRA_REPORT_CACHE_DIR``, else ``~/.cache/dra_report``."""
    env = os.environ.get("DRA_REPORT_CACHE_DIR")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "dra_report"


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True, eq=False)
class CapsuleFit:
    """Robot capsules fitted to a URDF, with what an audit needs to trace them.

    Attributes:
        capsules: the capsules, in their link frames.
        key: SHA-256 (hex) of the fit's inputs: the algorithm version, the fit parameters and
            the SHA-256 of the URDF and of every mesh file; names the cache file.
        urdf_sha256: SHA-256 of the URDF file.
        mesh_sha256: SHA-256 of each collision mesh file, by geometry name.
        cache_file: the cache file read or written (None when caching is off).
        from_cache: whether the capsules were read from the cache.
    """

    capsules: CapsuleSet
    key: str
    urdf_sha256: str
    mesh_sha256: Mapping[str, str] = field(default_factory=dict)
    cache_file: Path | None = None
    from_cache: bool = False


def _load_robot_models(
    urdf_path: str | Path, package_dirs: Sequence[str | Path] | None = None
) -> Any:
    """Build pinocchio's Model and collision GeometryModel from a URDF.

    Returns:
        ``(model, geometry_model)``.

    Raises:
        InputError: the URDF or one of its meshes cannot be read.
    """
    import pinocchio as pin

    from dra_report.resources import package_dirs as default_package_dirs

    dirs = [str(d) for d in (default_package_dirs() if package_dirs is None else package_dirs)]
    path = Path(urdf_path)
    if not path.is_file():
        raise InputError(path, [Problem("", "URDF file not found")])
    try:
        model, geometry_model = pin.buildModelsFromUrdf(
            str(path), dirs, geometry_types=pin.GeometryType.COLLISION
        )
    except (RuntimeError, ValueError) as exc:
        raise InputError(path, [Problem("", f"cannot build the robot model: {exc}")]) from exc
    return model, geometry_model


def fit_robot_capsules(
    urdf_path: str | Path,
    package_dirs: Sequence[str | Path] | None = None,
    *,
    max_capsules: int = 3,
    split_gain: float = 0.1,
    use_cache: bool = True,
) -> CapsuleFit:
    """Capsules for every collision geometry of a URDF, cached on disk.

    The cache file ``robot_capsules-KEY.json`` in :func:`cache_dir` holds the capsules, the key
    and the SHA-256 of the URDF and each mesh file. A cache file that cannot be read, or that
    does not match the key, is ignored and rewritten.

    Args:
        urdf_path: the URDF file.
        package_dirs: folders holding the ROS packages its ``package://`` URIs name; default
            :func:`dra_report.resources.package_dirs`.
        max_capsules: most capsules per mesh.
        split_gain: see :func:`fit_capsules`.
        use_cache: read and write the cache.

    Returns:
        The capsules and their provenance.

    Raises:
        InputError: the URDF or a mesh cannot be read, or a geometry cannot be fitted.
    """
    model, geometry_model = _load_robot_models(urdf_path, package_dirs)
    urdf_sha = _sha256(Path(urdf_path))
    mesh_sha: dict[str, str] = {}
    for g in geometry_model.geometryObjects:
        mesh = Path(str(g.meshPath))
        if mesh.is_file():
            mesh_sha[str(g.name)] = _sha256(mesh)
    params = {"max_capsules": int(max_capsules), "split_gain": float(split_gain)}
    key_data = {
        "version": FIT_VERSION,
        "params": params,
        "urdf_sha256": urdf_sha,
        "mesh_sha256": dict(sorted(mesh_sha.items())),
    }
    key = hashlib.sha256(json.dumps(key_data, sort_keys=True).encode()).hexdigest()
    path = cache_dir() / f"robot_capsules-{key}.json"
    if use_cache:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            if data.get("format") != _CACHE_FORMAT or data.get("key") != key:
                raise ValueError("cache file does not match")
            capsules = CapsuleSet.from_json(data["capsules"])
            return CapsuleFit(capsules, key, urdf_sha, mesh_sha, path, from_cache=True)
        except (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError):
            pass  # missing or corrupt: fit again and rewrite
    capsules = robot_capsules(
        geometry_model, model, max_capsules=max_capsules, split_gain=split_gain, source=urdf_path
    )
    if not use_cache:
        return CapsuleFit(capsules, key, urdf_sha, mesh_sha, None, from_cache=False)
    record = {
        "format": _CACHE_FORMAT,
        "key": key,
        "urdf": {"file": Path(urdf_path).name, "sha256": urdf_sha},
        "meshes": [
            {
                "geometry": str(g.name),
                "file": Path(str(g.meshPath)).name,
                "sha256": mesh_sha[g.name],
            }
            for g in geometry_model.geometryObjects
            if g.name in mesh_sha
        ],
        **{k: v for k, v in key_data.items() if k in ("version", "params")},
        "capsules": capsules.to_json(),
    }
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(json.dumps(record, indent=1), encoding="utf-8")
        os.replace(tmp, path)
    except OSError:
        return CapsuleFit(capsules, key, urdf_sha, mesh_sha, None, from_cache=False)
    return CapsuleFit(capsules, key, urdf_sha, mesh_sha, path, from_cache=False)


# ---------------------------------------------------------------------------------------------
# Exact mode: distances to the collision meshes with coal


def _rotation_z_to(axis: FloatArray) -> FloatArray:
    """Rotations (..., 3, 3) taking +z to the unit vectors ``axis`` (..., 3); identity if 0."""
    norm = np.linalg.norm(axis, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.where(norm > 0, axis / norm, np.array([0.0, 0.0, 1.0]))
    # Rodrigues for the rotation from e_z to z: R = I + [v]x + [v]x^2 / (1 + c), v = e_z x z.
    c = z[..., 2]
    vx, vy = -z[..., 1], z[..., 0]
    k = np.where(c > -1.0 + 1e-12, 1.0 / np.maximum(1.0 + c, 1e-300), 0.0)
    rot = np.zeros((*z.shape[:-1], 3, 3))
    rot[..., 0, 0] = 1.0 - k * vy * vy
    rot[..., 0, 1] = k * vx * vy
    rot[..., 0, 2] = vy
    rot[..., 1, 0] = k * vx * vy
    rot[..., 1, 1] = 1.0 - k * vx * vx
    rot[..., 1, 2] = -vx
    rot[..., 2, 0] = -vy
    rot[..., 2, 1] = vx
    rot[..., 2, 2] = c
    flip = c <= -1.0 + 1e-12  # z = -e_z: half turn about x
    rot[flip] = np.diag([1.0, -1.0, -1.0])
    return rot


class MeshDistance:
    """Exact distance from human capsules to the robot's collision geometry (coal).

    Capsule mode's robot capsules contain the collision meshes, so a capsule distance is a
    lower bound of the mesh distance of its link. Per frame, the (human capsule, link) pairs
    are visited in increasing order of that lower bound, and coal is called only while the
    lower bound is below the best mesh distance found so far in the frame (and, before each
    mesh call but the first, only while the distance to the mesh's convex hull, a tighter lower
    bound that costs a few microseconds, is below it too): the result is the exact minimum
    over all pairs (for non-negative distances; in penetration coal's signed
    distance, which the caller clamps, is reported for the pair found).

    Args:
        geometry_model: pinocchio GeometryModel of the collision geometry.
        model: the pinocchio Model (for the link frames).
        capsules: the robot capsules (from :func:`robot_capsules` or
            :func:`fit_robot_capsules`); fitted here when None.

    Attributes:
        geometry_names: name of each collision geometry (``robot_index`` refers to these).
        geometry_links: link name of each collision geometry.
        link_names: the links that have collision geometry, in first-seen order.
        capsules: the robot capsules used for the lower bounds.
    """

    def __init__(self, geometry_model: Any, model: Any, capsules: CapsuleSet | None = None):
        import coal

        self._coal = coal
        placements = _link_placements(geometry_model, model)
        self.geometry_names = tuple(str(g.name) for g in geometry_model.geometryObjects)
        self.geometry_links = tuple(link for link, _, _ in placements)
        self.link_names = tuple(dict.fromkeys(self.geometry_links))
        self._objects = [g.geometry for g in geometry_model.geometryObjects]
        self._rot = np.array([rot for _, rot, _ in placements]).reshape(-1, 3, 3)
        self._pos = np.array([pos for _, _, pos in placements]).reshape(-1, 3)
        self.capsules = robot_capsules(geometry_model, model) if capsules is None else capsules
        missing = [n for n in self.link_names if not self.capsules.owned_by(n).size]
        if missing:
            raise ValueError(f"no capsules for the links {missing}: they cannot be pruned")
        self._link_of_geometry = np.array(
            [self.link_names.index(link) for link in self.geometry_links], dtype=np.int64
        )
        self._geometries_of_link = [
            np.flatnonzero(self._link_of_geometry == j) for j in range(len(self.link_names))
        ]
        self.calls = 0  # coal.distance calls on the meshes so far (for measuring the pruning)
        self._hulls = [_convex_hull(geom) for geom in self._objects]

    def __call__(
        self,
        human_a: ArrayLike,
        human_b: ArrayLike,
        human_r: ArrayLike,
        rotation: ArrayLike,
        translation_m: ArrayLike,
        link_names: Sequence[str],
        *,
        chunk_frames: int = 256,
    ) -> ClosestPair:
        """The closest (human capsule, collision geometry) pair of every frame.

        Args:
            human_a: first axis end of each human capsule per frame, shape (N, H, 3), in m in
                the base frame; NaN coordinates make that capsule be ignored in that frame.
            human_b: second axis end of each human capsule, shape (N, H, 3), in m.
            human_r: radius of each human capsule in m, shape (H,).
            rotation: rotation of each link frame in the base frame, shape (N, L, 3, 3).
            translation_m: origin of each link frame in the base frame in m, shape (N, L, 3).
            link_names: the L link names the poses are given for.
            chunk_frames: frames whose lower bounds are computed together.

        Returns:
            The closest pair of every frame, ``robot_index`` indexing :attr:`geometry_names`;
            points are coal's nearest points (on the surfaces) and ``direction`` is the unit
            vector from the robot point to the human point (from coal's normal in
            penetration). Frames without a valid human capsule: NaN and -1.

        Raises:
            FrameNotFound: a link with collision geometry is not among ``link_names``.
        """
        coal = self._coal
        ha, hb, hr = _check_capsule_arrays(human_a, human_b, human_r, "human")
        rot = np.asarray(rotation, dtype=np.float64)
        pos = np.asarray(translation_m, dtype=np.float64)
        n = ha.shape[0]
        names = list(link_names)
        if rot.shape != (n, len(names), 3, 3) or pos.shape != (n, len(names), 3):
            raise ValueError(
                f"poses must be rotation ({n}, {len(names)}, 3, 3) and translation_m "
                f"({n}, {len(names)}, 3); got {rot.shape} and {pos.shape}"
            )
        for link in self.link_names:
            if link not in names:
                raise FrameNotFound(None, "link_names", link, names, what="link")
        pose_index = np.array([names.index(link) for link in self.link_names], dtype=np.int64)
        caps = self.capsules
        cap_link = np.array(
            [self.link_names.index(caps.owner_names[o]) for o in caps.owner], dtype=np.int64
        )
        out_d = np.full(n, np.nan)
        out_h = np.full(n, -1, dtype=np.int64)
        out_g = np.full(n, -1, dtype=np.int64)
        out_ph = np.full((n, 3), np.nan)
        out_pr = np.full((n, 3), np.nan)
        out_dir = np.full((n, 3), np.nan)
        # Per call, so that threads may share one MeshDistance.
        shapes = [coal.Capsule(float(r), 0.0) for r in hr]
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        n_links = len(self.link_names)
        for start in range(0, n, max(1, int(chunk_frames))):
            sl = slice(start, min(n, start + max(1, int(chunk_frames))))
            r_l = rot[sl][:, pose_index]  # (C, L, 3, 3)
            p_l = pos[sl][:, pose_index]
            cap_a, cap_b = caps.posed(r_l, p_l, self.link_names)
            pair = capsule_distance(
                ha[sl][:, :, None],
                hb[sl][:, :, None],
                hr[None, :, None],
                cap_a[:, None],
                cap_b[:, None],
                caps.radius_m[None, None, :],
            )  # (C, H, K)
            lower = np.full((*pair.shape[:2], n_links), np.inf)
            for j in range(n_links):
                lower[:, :, j] = np.fmin.reduce(pair[:, :, cap_link == j], axis=2)
            lower[np.isnan(lower)] = np.inf
            # Poses of the human capsules (coal capsules lie along z) and of the geometries.
            centre = 0.5 * (ha[sl] + hb[sl])
            half = 0.5 * np.linalg.norm(hb[sl] - ha[sl], axis=2)
            h_rot = _rotation_z_to(hb[sl] - ha[sl])
            g_rot = np.einsum("clij,ljk->clik", r_l[:, self._link_of_geometry], self._rot)
            g_pos = (
                np.einsum("clij,lj->cli", r_l[:, self._link_of_geometry], self._pos)
                + p_l[:, self._link_of_geometry]
            )
            for ci in range(lower.shape[0]):
                flat = lower[ci].reshape(-1)
                bounds = flat.tolist()  # plain floats: this loop runs per frame
                best = math.inf
                found: tuple[int, int, FloatArray, FloatArray, FloatArray] | None = None
                for k in np.argsort(flat, kind="stable").tolist():
                    if not bounds[k] < best:
                        break
                    h, j = divmod(k, n_links)
                    shapes[h].halfLength = float(half[ci, h])
                    tf_h = coal.Transform3s(h_rot[ci, h], centre[ci, h])
                    for gi in self._geometries_of_link[j]:
                        g = int(gi)
                        tf_g = coal.Transform3s(g_rot[ci, g], g_pos[ci, g])
                        hull = self._hulls[g]
                        if hull is not None and best < math.inf:
                            # The convex hull holds the mesh, so its distance (a few us, not
                            # a BVH traversal) is a lower bound of the mesh distance.
                            result.clear()
                            if coal.distance(shapes[h], tf_h, hull, tf_g, request, result) >= best:
                                continue
                        result.clear()
                        if best < math.inf:
                            # coal prunes its BVH traversal against the result's current
                            # minimum: a pair that cannot beat the best so far costs little.
                            result.min_distance = best
                        dist = coal.distance(
                            shapes[h], tf_h, self._objects[g], tf_g, request, result
                        )
                        self.calls += 1
                        if dist < best:
                            best = dist
                            found = (
                                h,
                                g,
                                np.array(result.getNearestPoint1()),
                                np.array(result.getNearestPoint2()),
                                np.array(result.normal),
                            )
                if found is None:
                    continue
                i = start + ci
                h, g, p_h, p_r, normal = found
                out_d[i], out_h[i], out_g[i] = best, h, g
                out_ph[i], out_pr[i] = p_h, p_r
                gap = p_h - p_r
                norm = math.sqrt(float(gap @ gap))
                # coal's normal points from the first object (human) to the second (robot).
                out_dir[i] = gap / norm if best > 0 and norm > 0 else -normal
        return ClosestPair(out_d, out_h, out_g, out_ph, out_pr, out_dir)
