"""The pipeline on scripted scenes with known answers (METHOD.md sections 1, 2, 4)."""

import math

import numpy as np
import pytest

from dra_report.assessment import assess, head_yaw_deviation_deg
from dra_report.cell import load_cell
from tests.scenes import make_scene, standing, yaw_towards

OMEGA = 0.5  # rad/s, base rotation
FLOOR_Z = -0.9  # the robot stands on a 0.9 m pedestal: the floor is 0.9 m below its base


@pytest.fixture(scope="module")
def robot(example_cell):
    return example_cell.robot


def still(robot, seconds=2.0, rate=125.0, q0=None):
    t = np.arange(0, seconds, 1 / rate)
    q = np.tile(np.zeros(6) if q0 is None else q0, (len(t), 1))
    return t, q


def rotating(robot, omega=OMEGA, seconds=2.0, rate=125.0):
    t = np.arange(0, seconds, 1 / rate)
    q = np.zeros((len(t), 6))
    q[:, 0] = omega * (t - seconds / 2)  # passes q = 0 (stretched arm along -x) mid-way
    qd = np.zeros_like(q)
    qd[:, 0] = omega
    return t, q, qd


def tcp_xy(robot, q=None):
    _, p = robot.tcp_pose(np.zeros(6) if q is None else q)
    return p[0, :2]


def test_person_far_outside_reach_gives_zero(example_cell, robot):
    t, q = still(robot)
    tcp = tcp_xy(robot)
    pos = (4.0, 0.0)
    person = standing(*pos, yaw_towards(pos, tcp), z=FLOOR_Z)
    a = assess(example_cell, make_scene(t, q, robot.joint_names, {"1": person}))
    tl = a.timeline
    assert (tl.distance_m > a.parameters.d_reach_m).all()
    for col in ("r_distance", "r_velocity", "r_total"):
        assert (tl[col] == 0).all(), col
    assert tl.r_phh.max() < 1e-3 and tl.phh_deg.max() < 1.0
    assert a.exceedances.empty
    assert (tl.data_quality == "ok").all() and a.coverage["any"] == 1.0


def test_moving_robot_far_person_gated(write_cell, robot):
    cell = load_cell(write_cell({"indicators": {"velocity": {"point": "tcp"}}}))
    t, q, qd = rotating(robot, omega=1.0)
    person = standing(4.0, 0.0, math.pi, z=FLOOR_Z)
    tl = assess(cell, make_scene(t, q, robot.joint_names, {"1": person}, qd_rad_s=qd)).timeline
    assert (tl.r_distance == 0).all()
    assert (tl.r_velocity > 0).all()  # r_V itself knows no distance (paper Eq. 8)
    assert (tl.r_total == 0).all()  # the gate: d >= d_reach


def test_base_rotation_tcp_speed_is_omega_times_radius(write_cell, robot):
    cell = load_cell(write_cell({"indicators": {"velocity": {"point": "tcp"}}}))
    t, q, qd = rotating(robot)
    person = standing(0.0, 1.0, 0.0, z=FLOOR_Z)
    tl = assess(cell, make_scene(t, q, robot.joint_names, {"1": person}, qd_rad_s=qd)).timeline
    radius = np.linalg.norm(tcp_xy(robot))
    np.testing.assert_allclose(tl.speed_mps, OMEGA * radius, rtol=1e-9)


def test_joint_velocities_from_central_differences(write_cell, robot):
    cell = load_cell(write_cell({"indicators": {"velocity": {"point": "tcp"}}}))
    t, q, _ = rotating(robot)
    person = standing(0.0, 1.0, 0.0, z=FLOOR_Z)
    tl = assess(cell, make_scene(t, q, robot.joint_names, {"1": person})).timeline
    np.testing.assert_allclose(tl.speed_mps, OMEGA * np.linalg.norm(tcp_xy(robot)), rtol=1e-9)


@pytest.mark.parametrize(
    ("facing", "expected_deg", "expected_r"), [("towards", 0.0, 0.0), ("away", 180.0, 1.0)]
)
def test_head_towards_and_away_from_tcp(example_cell, robot, facing, expected_deg, expected_r):
    t, q = still(robot)
    pos = (-0.8, 0.9)
    yaw = yaw_towards(pos, tcp_xy(robot)) + (0.0 if facing == "towards" else math.pi)
    tl = assess(
        example_cell, make_scene(t, q, robot.joint_names, {"1": standing(*pos, yaw, FLOOR_Z)})
    ).timeline
    np.testing.assert_allclose(tl.phh_deg, expected_deg, atol=1e-6)
    np.testing.assert_allclose(tl.r_phh, expected_r, atol=1e-9)


@pytest.mark.parametrize(("omega", "sign"), [(OMEGA, 1.0), (-OMEGA, -1.0)])
def test_robot_moving_at_and_away_from_person(example_cell, robot, omega, sign):
    t = np.arange(0, 0.2, 1 / 125)
    q = np.zeros((len(t), 6))
    q[:, 0] = omega * (t - 0.1)
    qd = np.zeros_like(q)
    qd[:, 0] = omega
    tcp = tcp_xy(robot)
    tangent = np.array([-tcp[1], tcp[0]]) / np.linalg.norm(tcp)  # direction of motion for omega > 0
    _, tcp3 = robot.tcp_pose(np.zeros(6))
    pos = tcp + 0.6 * tangent
    person = standing(*pos, yaw_towards(pos, tcp), z=float(tcp3[0, 2]) - 0.95)  # hips at TCP height
    tl = assess(
        example_cell, make_scene(t, q, robot.joint_names, {"1": person}, qd_rad_s=qd)
    ).timeline
    assert (sign * tl.cos_theta > 0.9).all(), tl.cos_theta.describe()


def test_frame_value_is_maximum_over_persons(example_cell, robot):
    t, q = still(robot)
    tcp = tcp_xy(robot)
    near_pos, far_pos = (-0.9, 0.8), (3.0, 0.0)
    persons = {
        "near": standing(*near_pos, yaw_towards(near_pos, tcp) + math.pi, FLOOR_Z),
        "far": standing(*far_pos, yaw_towards(far_pos, tcp), FLOOR_Z),
    }
    a = assess(example_cell, make_scene(t, q, robot.joint_names, persons))
    tl, pp = a.timeline, a.per_person
    assert set(pp.person.unique()) == {"near", "far"}
    assert (tl.person_distance == "near").all() and (tl.person_phh == "near").all()
    near = pp[pp.person == "near"].reset_index(drop=True)
    np.testing.assert_allclose(tl.r_distance, near.r_distance)
    np.testing.assert_allclose(
        tl.distance_m, np.minimum(near.distance_m, pp[pp.person == "far"].distance_m.to_numpy())
    )


def test_missing_head_keypoints_are_worst_case_and_flagged(example_cell, robot):
    t, q = still(robot)
    person = standing(-0.8, 0.9, 0.0, FLOOR_Z)
    for k in ("nose", "left_ear", "right_ear"):
        del person[k]
    tl = assess(example_cell, make_scene(t, q, robot.joint_names, {"1": person})).timeline
    assert (tl.r_phh == 1.0).all() and tl.phh_deg.isna().all()
    assert tl.data_quality.str.contains("head_unknown").all()


def test_missing_head_ignored_when_cell_says_so(write_cell, robot):
    cell = load_cell(write_cell({"indicators": {"phh": {"missing": "ignore"}, "gate": "none"}}))
    t, q = still(robot)
    person = standing(-0.8, 0.9, 0.0, FLOOR_Z)
    for k in ("nose", "left_ear", "right_ear"):
        del person[k]
    tl = assess(cell, make_scene(t, q, robot.joint_names, {"1": person})).timeline
    assert tl.r_phh.isna().all()
    np.testing.assert_allclose(tl.r_total, (tl.r_distance + tl.r_velocity) / 2)


def test_closest_body_part_and_link_reported(example_cell, robot):
    t, q = still(robot)
    tl = assess(
        example_cell, make_scene(t, q, robot.joint_names, {"1": standing(-0.8, 0.9, 0.0, FLOOR_Z)})
    ).timeline
    assert tl.closest_body_part.notna().all() and tl.closest_link.notna().all()
    assert tl.closest_region.notna().all()


def test_exceedances_carry_attribution(example_cell, robot):
    t, q = still(robot)
    tcp = tcp_xy(robot)
    pos = tcp + np.array([0.3, 0.3])
    a = assess(
        example_cell, make_scene(t, q, robot.joint_names, {"7": standing(*pos, 0.0, FLOOR_Z)})
    )
    ex = a.exceedances
    crit = ex[(ex.indicator == "distance") & (ex.level == "critical")]
    assert len(crit) == 1
    row = crit.iloc[0]
    assert row.person == "7" and row.body_part and row.link
    assert row.start_s == 0.0 and row.duration_s == pytest.approx(2.0, abs=1e-9)


def test_head_yaw_deviation_unit():
    fwd = np.array([[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0.5], [0, 0, 1.0]])
    head = np.zeros((4, 3))
    tcp = np.array([[2.0, 0, 5], [2.0, 0, 0], [2.0, 0, 0], [2.0, 0, 0]])
    np.testing.assert_allclose(head_yaw_deviation_deg(fwd, head, tcp)[:3], [0, 90, 180])
    assert np.isnan(head_yaw_deviation_deg(fwd, head, tcp)[3])  # looking straight up: no yaw


def test_mesh_mode_distance_not_below_capsule_mode(write_cell, example_cell, robot):
    cell = load_cell(write_cell({"geometry": {"robot": "mesh"}}))
    t, q, qd = rotating(robot, seconds=0.4)
    scene = make_scene(
        t, q, robot.joint_names, {"1": standing(-0.8, 0.9, 0.0, FLOOR_Z)}, qd_rad_s=qd
    )
    mesh = assess(cell, scene).timeline
    caps = assess(example_cell, scene).timeline
    assert (mesh.distance_m >= caps.distance_m - 1e-9).all()
    assert (mesh.distance_m - caps.distance_m).median() < 0.1
    assert mesh.closest_link.notna().all()
