"""The monitor's compiled frame kernel: the packed constants give the unpacked call's numbers."""

from __future__ import annotations

import numpy as np
import pytest

from dra_report.kernels import (
    INT_COLUMNS,
    OUT_COLUMNS,
    FrameKernel,
    _all_finite,
    _frame_kernel,
    _packed_frame_kernel,
)


@pytest.fixture(scope="module")
def kernel(example_cell):
    from dra_report.assessment.quantities import _HumanBody, _RobotSurface
    from dra_report.parameters import derive_parameters
    from dra_report.skeletons import load_skeleton

    skeleton = load_skeleton("azure_kinect_32")
    return FrameKernel(
        example_cell.robot,
        _RobotSurface(example_cell),
        _HumanBody.of(skeleton),
        skeleton,
        derive_parameters(example_cell),
    )


def _unpacked(k: FrameKernel, q, qd, kp, heads, out, out_int) -> float:
    slot, tcp_rotation, tcp_translation = k.tcp
    return _frame_kernel(
        q,
        qd,
        kp,
        heads if heads is not None else k._no_heads,
        heads is not None,
        k.joint_parent,
        k.joint_prismatic,
        k.joint_rotation,
        k.joint_translation,
        k.joint_axis,
        k.root_rotation,
        k.root_origin,
        k.link_slot,
        k.link_rotation,
        k.link_translation,
        slot,
        tcp_rotation,
        tcp_translation,
        k.cap_link,
        k.cap_a,
        k.cap_b,
        k.cap_radius,
        k.hum_from,
        k.hum_to,
        k.hum_radius,
        k.hum_region,
        k.head_index,
        k.nose,
        k.ears[0],
        k.ears[1],
        k.quat_axis,
        k.use_quaternion,
        k.fp,
        k.pfl_limits,
        out,
        out_int,
    )


@pytest.mark.parametrize("with_heads", [False, True], ids=["no-heads", "heads"])
def test_packed_constants_give_the_same_frame(kernel, with_heads):
    rng = np.random.default_rng(7)
    j, k = len(kernel.joint_parent), 32
    n_p = 3
    for _ in range(20):
        q, qd = rng.uniform(-2, 2, j), rng.uniform(-1, 1, j)
        kp = rng.uniform(-1.5, 1.5, (n_p, k, 3))
        kp[1, rng.integers(0, k, 5)] = np.nan  # an incomplete skeleton
        kp[2] = np.nan  # nobody
        heads = rng.normal(size=(n_p, 4)) if with_heads else None
        expected = np.empty((n_p, len(OUT_COLUMNS))), np.empty((n_p, len(INT_COLUMNS)), np.int64)
        got = np.empty_like(expected[0]), np.empty_like(expected[1])
        speed = _unpacked(kernel, q, qd, kp, heads, *expected)
        assert kernel(q, qd, kp, heads, *got) == speed
        np.testing.assert_array_equal(got[0], expected[0])
        np.testing.assert_array_equal(got[1], expected[1])
        has_heads = heads is not None
        packed = (kernel.packed_f, kernel.packed_i)
        direct = _packed_frame_kernel(
            q, qd, kp, heads if has_heads else np.zeros((n_p, 4)), has_heads, *packed, *got
        )
        assert direct == speed
        assert speed > 0 and np.isfinite(got[0][0]).sum() > 5


def test_packed_header_describes_the_layout(kernel):
    j, n_l, n_c, n_h, n_r, n_fp = kernel.packed_i[:6]
    assert (j, n_l, n_c, n_h) == (
        len(kernel.joint_parent),
        len(kernel.link_slot),
        len(kernel.cap_link),
        len(kernel.hum_from),
    )
    assert len(kernel.packed_i) == 12 + 2 * j + n_l + n_c + 3 * n_h
    assert len(kernel.packed_f) == 15 * j + 12 * n_l + 24 + 7 * n_c + n_h + 3 + n_fp + n_r


def test_all_finite():
    assert _all_finite(np.array([0.0, -1e308, 3.0]))
    assert not _all_finite(np.array([0.0, np.nan]))
    assert not _all_finite(np.array([-np.inf, 1.0]))
