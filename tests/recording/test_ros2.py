"""`auvcover export-ros2`: a ROS 2 bag (MCAP storage) read back with rosbags (issue 15 §4)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import trimesh
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from typer.testing import CliRunner

from auvcover.cli import app
from auvcover.recording import Recorder, iter_log_messages
from auvcover.recording.ros2 import export_ros2

N = 40


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    path = tmp_path_factory.mktemp("ros2") / "log.mcap"
    world = trimesh.creation.box(extents=(4.0, 6.0, 8.0))
    world.apply_translation([10.0, 0.0, 12.0])
    with Recorder(path) as rec:
        rec.meta(
            {
                "name": "t",
                "type": "coverage",
                "seed": 0,
                "dt_s": 0.1,
                "plan": None,
                "mission": {
                    "sonar": {
                        "model": "scanning",
                        "step_deg": 1.8,
                        "sector_deg": 180.0,
                        "sector_period_s": 4.0,
                        "min_range_m": 0.3,
                        "max_range_m": 20.0,
                    }
                },
            }
        )
        rec.world_mesh(world)
        rec.plan([("loop1", np.array([[0.0, 0.0, 10.0], [5.0, 0.0, 10.0], [5.0, 5.0, 10.0]]))])
        for k in range(N):
            t = 0.5 * k
            true = np.array([0.2 * k, 1.0, 10.0, 0.05 * k])
            rec.telemetry(
                t,
                true,
                true + np.array([0.1, -0.2, 0.01, 0.002]),
                {
                    "offset_m": 5.0,
                    "d_m": 5.0,
                    "e_hf_m": 0.0,
                    "slope_rad": 0.0,
                    "true_d_m": 5.0,
                    "true_e_m": 0.0,
                    "clearance_m": 3.0,
                },
                {"behaviour": "follow", "state": "follow", "loop": 0, "lap": 0},
            )
            rec.beams(
                np.array([t, t + 0.04, t + 0.08]),
                np.radians([10.0, 11.8, 13.6]),
                np.array([5.0, math.nan, 6.0]),
                "horizontal",
                (0.5, 0.0),
                20.0,
            )
            if k % 10 == 0:
                rec.map_cloud(t, np.arange(30, dtype=float).reshape(10, 3))
    return path, world


def _read(bag):
    ts = get_typestore(Stores.ROS2_HUMBLE)
    out: dict[str, list] = {}
    with Reader(bag) as rd:
        assert (bag / "bag.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"
        assert "storage_identifier: mcap" in (bag / "metadata.yaml").read_text()
        types = {c.topic: c.msgtype for c in rd.connections}
        for conn, ns, raw in rd.messages():
            out.setdefault(conn.topic, []).append((ns, ts.deserialize_cdr(raw, conn.msgtype)))
    return types, out


def test_bag_reads_back_with_rosbags(log, tmp_path):
    path, world = log
    res = export_ros2(path, tmp_path / "bag")
    assert sorted(p.name for p in (tmp_path / "bag").iterdir()) == ["bag.mcap", "metadata.yaml"]
    assert not list(tmp_path.glob(".*part*"))
    types, msgs = _read(tmp_path / "bag")
    assert types == {
        "/tf_static": "tf2_msgs/msg/TFMessage",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/truth/odom": "nav_msgs/msg/Odometry",
        "/nav/odom": "nav_msgs/msg/Odometry",
        "/sonar/scan": "sensor_msgs/msg/LaserScan",
        "/map/occupied": "sensor_msgs/msg/PointCloud2",
        "/world/mesh": "visualization_msgs/msg/MarkerArray",
        "/plan": "visualization_msgs/msg/MarkerArray",
    }
    counts = {t: len(v) for t, v in msgs.items()}
    assert counts == res.counts
    assert counts["/tf"] == 2 * N and counts["/truth/odom"] == counts["/nav/odom"] == N
    assert counts["/sonar/scan"] == N and counts["/map/occupied"] == 4
    # one pose: the estimate at sample 7, in world, child base_link_nav
    ns, odo = msgs["/nav/odom"][7]
    assert ns == 3_500_000_000 and odo.header.frame_id == "world"
    assert odo.child_frame_id == "base_link_nav"
    p = odo.pose.pose.position
    assert (p.x, p.y, p.z) == pytest.approx((1.5, 0.8, 10.01))
    q = odo.pose.pose.orientation
    assert 2.0 * math.atan2(q.z, q.w) == pytest.approx(0.35 + 0.002)
    # twist in the body: 0.4 m/s north at heading 0.352 rad
    assert odo.twist.twist.linear.x == pytest.approx(0.4 * math.cos(0.352), abs=1e-6)
    assert odo.twist.twist.angular.z == pytest.approx(0.1, abs=1e-6)
    # the frames: world -> base_link, world -> base_link_nav; map -> world and the sonar static
    children = {m.transforms[0].child_frame_id for _ns, m in msgs["/tf"]}
    assert children == {"base_link", "base_link_nav"}
    static = msgs["/tf_static"][-1][1].transforms
    assert {(s.header.frame_id, s.child_frame_id) for s in static} == {
        ("map", "world"),
        ("base_link_nav", "sonar"),
    }
    _, scan = msgs["/sonar/scan"][0]
    assert scan.header.frame_id == "sonar" and scan.range_max == 20.0
    assert scan.ranges[0] == pytest.approx(5.0) and math.isinf(scan.ranges[1])
    assert scan.angle_increment == pytest.approx(math.radians(1.8))
    assert scan.time_increment == pytest.approx(0.04)
    _, cloud = msgs["/map/occupied"][0]
    xyz = np.frombuffer(cloud.data.tobytes(), dtype=np.float32).reshape(-1, 3)
    assert cloud.width == 10 and np.allclose(xyz, np.arange(30).reshape(10, 3))
    # the world as one TRIANGLE_LIST in world, vertices where the mesh is
    _, arr = msgs["/world/mesh"][0]
    (marker,) = arr.markers
    assert marker.type == marker.TRIANGLE_LIST and marker.header.frame_id == "world"
    pts = np.array([[v.x, v.y, v.z] for v in marker.points])
    assert len(pts) == 3 * len(world.faces)
    assert np.abs(pts - world.vertices[world.faces].reshape(-1, 3)).max() < 1e-4
    (line,) = msgs["/plan"][0][1].markers
    assert line.type == line.LINE_STRIP and [v.y for v in line.points] == [0.0, 0.0, 5.0]


def test_cli_export_ros2_and_its_errors(log, tmp_path):
    path, _ = log
    out = tmp_path / "bag"
    res = CliRunner().invoke(app, ["export-ros2", str(path), "-o", str(out), "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    n_log = sum(1 for _ in iter_log_messages(path, ["/truth/pose"]))
    assert doc["messages"]["/truth/odom"] == n_log == N
    again = CliRunner().invoke(app, ["export-ros2", str(path), "-o", str(out)])
    assert again.exit_code == 2 and "already exists" in again.output
    missing = CliRunner().invoke(
        app, ["export-ros2", str(tmp_path / "nosuch.mcap"), "-o", str(tmp_path / "b2")]
    )
    assert missing.exit_code == 2 and "not found" in missing.output
    assert not (tmp_path / "b2").exists() and not list(tmp_path.glob(".b2*"))
