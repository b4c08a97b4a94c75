"""A spatial sensor's angular velocity (issue 23 item 6: /sensors/NAME/angular_velocity, N x 3,
inertial, rad/s), against answers that do not read it: on a rigid body the frame's own
A omega_body (the recorded orientation and body-frame rate) and the rigid-body relation
v_b - v_a = w x (r_b - r_a) of two of its points, both to round-off; at the tip of the bundled
free flexible beam (data/bodies/beam3d-4el-k3.h5) the w that two short segments across the tip
section give from their points' recorded positions and velocities (v_b - v_a = w x (r_b - r_a)),
which differs from the frame's by the elastic rotation rate. A point mass, which has no
orientation, records none. No DOLFINx. SI units."""
import copy
from pathlib import Path

import h5py
import numpy as np
import pytest

from stepper.model.frames.spatial import quaternion_matrix
from stepper.scene.parse import build, parse_scene
from stepper.simulate import simulate

BODIES = Path(__file__).resolve().parent.parent / "data" / "bodies"
ACROSS = 0.01  # m: the segments across the tip section, along body y and z


def run(raw, method="ffr", **files):
    s = parse_scene(copy.deepcopy(raw), BODIES / "sensors.toml")
    problem, sensors = build(s)
    return simulate(problem, s.newmark, s.solver["duration"], sensors, method, show_progress=False, **files).recorder


def frame_rate(rec, body):
    """The frame's angular velocity A omega_body (inertial), from the recorded orientation."""
    frame = rec.angle(body)
    A = np.array([quaternion_matrix(p) for p in frame["orientation"]])
    return np.einsum("tab,tb->ta", A, frame["angular_velocity"]), A


def rate_from_segments(origin, ends, segments):
    """The least-squares w of v_end - v_origin = w x d over the segments d (rows x 3 each)."""
    w = []
    for i in range(len(origin["velocity"])):
        rows = [np.array([[0.0, d[i, 2], -d[i, 1]], [-d[i, 2], 0.0, d[i, 0]], [d[i, 1], -d[i, 0], 0.0]])
                for d in segments]  # w x d = -d~ w
        rhs = [end["velocity"][i] - origin["velocity"][i] for end in ends]
        w.append(np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0])
    return np.array(w)


def test_a_rigid_body_s_sensor_turns_with_its_frame(tmp_path):
    """A free block tumbling about a skew axis (its moments distinct, so omega wanders in the body):
    two sensors' angular velocity is A omega_body and carries their relative velocity, to round-off;
    a point mass riding along records none; the result file and CSV hold it, inertial, rad/s."""
    block = {"name": "block", "kind": "rigid", "mass": 3.0, "inertia": [0.1, 0.25, 0.3],
             "angular_velocity": [2.0, 0.3, 1.0], "quaternion": [0.8, 0.0, 0.6, 0.0]}
    ball = {"name": "ball", "kind": "point_mass", "mass": 0.5, "position": [1.0, 0.0, 0.0]}
    raw = {"units": "SI", "solver": {"method": "ffr", "dt": 1e-3, "duration": 1.0}, "bodies": [block, ball],
           "sensors": [{"name": "a", "body": "block", "point": [0.2, -0.1, 0.05]},
                       {"name": "b", "body": "block", "point": [-0.1, 0.3, 0.2]}, {"name": "at", "body": "ball"}]}
    rec = run(raw, out=tmp_path / "r.h5", csv=tmp_path / "r.csv")
    w_frame, _ = frame_rate(rec, "block")
    a, b = rec.point("a"), rec.point("b")
    scale = np.abs(w_frame).max()
    assert np.abs(w_frame - rec.angle("block")["angular_velocity"]).max() > 0.3 * scale  # A matters
    for sensor in (a, b):
        assert np.abs(sensor["angular_velocity"] - w_frame).max() <= 1e-14 * scale
    relative = np.cross(a["angular_velocity"], b["position"] - a["position"])
    assert np.abs(b["velocity"] - a["velocity"] - relative).max() <= 1e-13 * scale
    assert "angular_velocity" not in rec.point("at")  # a point mass has no orientation
    with h5py.File(tmp_path / "r.h5") as f:
        g = f["sensors/a/angular_velocity"]
        assert g.shape == (len(f["time"]), 3) and dict(g.attrs) == {"frame": "inertial", "units": "rad/s"}
        assert np.array_equal(g[()], a["angular_velocity"]) and "angular_velocity" not in f["sensors/at"]
    header = (tmp_path / "r.csv").read_text().splitlines()[0].split(",")
    assert [c for c in header if c.startswith("a.angular")] == [f"a.angular_velocity_{x}_rad_per_s" for x in "xyz"]


def beam(method, duration=0.05):
    """The bundled free spatial beam (L = 1 m), spun up about a skew axis (floating methods), pushed
    and twisted at the tip; sensors at the tip's axis and ACROSS off it along body y and z."""
    spin = {} if method == "linear" else {"angular_velocity": [1.0, 0.0, 3.0]}  # the linear model starts at rest
    triangle = {"kind": "triangle", "rise": 0.005}
    raw = {"units": "SI", "solver": {"method": method, "dt": 1e-4, "duration": duration},
           "effects": ["floating_frame", "elasticity", "centrifugal", "coriolis"],
           "bodies": [{"name": "beam", "kind": "flexible", "body_file": "beam3d-4el-k3.h5", **spin}],
           "loads": [{"name": "push", "body": "beam", "point": [1.0, 0.0, 0.0], "direction": [0.0, 1.0, 0.3],
                      "frame": "inertial", "magnitude": {**triangle, "peak": 10.0}},
                     {"name": "twist", "kind": "torque", "body": "beam", "point": [1.0, 0.0, 0.0],
                      "axis": [1.0, 0.0, 0.0], "frame": "inertial", "magnitude": {**triangle, "peak": 0.002}}],
           "sensors": [{"name": "tip", "body": "beam", "point": [1.0, 0.0, 0.0]},
                       {"name": "tip_y", "body": "beam", "point": [1.0, ACROSS, 0.0]},
                       {"name": "tip_z", "body": "beam", "point": [1.0, 0.0, ACROSS]}]}
    return run(raw, method)


@pytest.mark.parametrize("method", ["ffr", "ibs-reduced"])
def test_a_flexible_tip_turns_with_its_section(method):
    """The tip's angular velocity is the frame's plus the section's elastic rotation rate, turned:
    A (omega + N_rot q'). Two segments across the tip section (the beam carries its off-axis points
    with the section's small rotation theta: d = A (d0 + theta x d0)) give it from their recorded
    ends: v_b - v_a = w x d + A theta' x (theta x d0), so the estimate is off by at most
    sqrt(2) |theta| |theta'| (the least squares over e_y and e_z has a pseudo-inverse of norm 1),
    second order in the elastic rotation. |theta x d0| / |d0| <= |theta| from the segments' recorded
    ends, |theta'| <= the estimate's own elastic rate (with that error), so the bound is
    2 |theta| |w_est - w_frame| at every step; measured 0.27 (ffr) and 0.33 (ibs-reduced) of it,
    4.9e-4 and 6.6e-4 rad/s of an elastic rate up to 5 rad/s. Leaving out the elastic rate breaks
    it by 37x at every step after the first, leaving out A by up to 1300x."""
    rec = beam(method)
    tip, ends = rec.point("tip"), [rec.point("tip_y"), rec.point("tip_z")]
    w_frame, A = frame_rate(rec, "beam")
    segments = [end["position"] - tip["position"] for end in ends]
    w_est = rate_from_segments(tip, ends, segments)
    turned = [np.einsum("tba,tb->ta", A, d) / ACROSS for d in segments]  # back in the frame: e + theta x e
    theta = np.max([np.linalg.norm(d - e, axis=1) for d, e in zip(turned, np.eye(3)[1:])], axis=0)
    elastic = np.linalg.norm(w_est - w_frame, axis=1)
    assert elastic.max() > 4.0 and np.linalg.norm(tip["angular_velocity"] - w_frame, axis=1).max() > 4.0
    error = np.linalg.norm(tip["angular_velocity"] - w_est, axis=1)
    assert np.all(error <= 2 * theta * elastic * 1.05 + 1e-12), (error / (2 * theta * elastic + 1e-300)).max()


def test_a_linear_tip_turns_with_its_section_exactly():
    """The linear model's kinematics are linear in the small rotations, A0 (theta + N_rot q) at the
    frozen frame, so the reference segments A0 d0 give the section's rate exactly:
    v_b - v_a = A0 (theta' + N_rot q') x d0, to round-off."""
    rec = beam("linear")
    tip, ends = rec.point("tip"), [rec.point("tip_y"), rec.point("tip_z")]
    A0 = quaternion_matrix(rec.angle("beam")["orientation"][0])
    segments = [np.broadcast_to(A0 @ e * ACROSS, tip["position"].shape) for e in np.eye(3)[1:]]
    w_est = rate_from_segments(tip, ends, segments)
    w = tip["angular_velocity"]
    assert np.abs(w).max() > 1.0
    assert np.abs(w - w_est).max() <= 1e-9 * np.abs(w).max()
