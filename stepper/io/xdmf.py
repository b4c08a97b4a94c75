"""XDMF time series of the moving bodies for ParaView, written after a run from the states the
recorder copied at the configuration times: ``RESULT.<body>.xdmf``, its arrays in
``RESULT.<body>.h5`` (SI units).

A solid whose body file keeps its mesh (/mesh, docs/file-format.md) is written as its cells,
deformed, x = R + A (X + u) with u = basis @ q, and point data ``displacement`` (u, the elastic
displacement in the body frame's axes, m), ``velocity`` (inertial, m/s) and, where the file
stores stress modes, ``stress_xx`` ... ``stress_xy`` (stress_modes @ q, body-frame axes, Pa)
and ``von_mises`` (Pa, of that stress: not a linear combination, so made here). The mesh, basis
and stress modes are read here, after the run, never in the step loop. Other bodies (beams,
rigid outlines, point masses) are polylines through their nodal positions with their
``displacement`` from the first stored configuration.

The frame enters as its position R and rotation matrix A (with their rates) per output step,
from ``FRAMES`` by the body's number of frame coordinates: a spatial body adds its own there.
"""
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from stepper.io.body_file import read_mesh, stress_modes
from stepper.io.h5io import replacing

TOPOLOGY = {"tetra": "Tetrahedron", "tetra10": "Tetrahedron_10"}  # XDMF's names of the mesh cell types
STRESS = ("xx", "yy", "zz", "yz", "xz", "xy")  # the stress modes' components


@dataclass(frozen=True)
class FrameMotion:
    """A body's frame at one instant, inertial: origin R (3,), rotation A (3 x 3, body to inertial
    axes), their rates dR (3,) and angular velocity omega (3,), and the elastic coordinates q, dq."""

    R: np.ndarray
    A: np.ndarray
    dR: np.ndarray
    omega: np.ndarray
    q: np.ndarray
    dq: np.ndarray


def planar_frame(Q, dQ) -> FrameMotion:
    """[R_x, R_y, theta, q]: the planar rotation about z, embedded in space."""
    c, s = np.cos(Q[2]), np.sin(Q[2])
    return FrameMotion(np.array([Q[0], Q[1], 0.0]), np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]),
                       np.array([dQ[0], dQ[1], 0.0]), np.array([0.0, 0.0, dQ[2]]), Q[3:], dQ[3:])


def spatial_frame(Q, dQ) -> FrameMotion:
    """[R (3), phi (3), q] as the recorder keeps a floating spatial body (stepper.model.spatial_bodies):
    A = exp(phi~) by Rodrigues' formula, omega = A omega_body."""
    phi = np.asarray(Q[3:6], float)
    angle = float(np.linalg.norm(phi))
    K = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    a, b = (np.sin(angle) / angle, (1 - np.cos(angle)) / angle**2) if angle > 1e-8 else (1.0, 0.5)
    A = np.eye(3) + a * K + b * K @ K
    return FrameMotion(np.asarray(Q[:3], float), A, np.asarray(dQ[:3], float), A @ dQ[3:6], Q[6:], dQ[6:])


FRAMES = {3: planar_frame, 6: spatial_frame}  # by a body's frame coordinates (n_frame): its frame motion from (Q, dQ)


def deformed(X, u, du, m: FrameMotion):
    """Inertial positions x = R + A (X + u) and velocities dR + omega x A (X + u) + A du of nodes
    at X (n x 3) with elastic displacements u and rates du (n x 3, body-frame axes)."""
    r = (X + u) @ m.A.T
    return m.R + r, m.dR + np.cross(m.omega, r) + du @ m.A.T


def von_mises(sigma):
    """Von Mises stress of Voigt rows (n x 6: xx, yy, zz, yz, xz, xy), Pa."""
    xx, yy, zz, yz, xz, xy = sigma.T
    return np.sqrt(((xx - yy) ** 2 + (yy - zz) ** 2 + (zz - xx) ** 2) / 2 + 3 * (yz ** 2 + xz ** 2 + xy ** 2))


def _solid_frames(body, states):
    """(points, point data) per stored state of a floating solid."""
    file, basis = body.body, body.coords.basis
    X, node, component = file.node_coords, file.dof_node, file.dof_component
    stress = stress_modes(file, body.coords.name)
    motion = FRAMES.get(body.n_frame)
    if motion is None:
        raise ValueError(f"xdmf output of body {body.name!r}: no frame motion for {body.n_frame} frame coordinates "
                         f"(known: {sorted(FRAMES)}). Fix: leave output.xdmf out for this scene")

    def nodal(values):
        out = np.zeros_like(X)
        out[node, component] = values
        return out

    for Q, dQ in states:
        m = motion(Q, dQ)
        u, du = nodal(basis @ m.q), nodal(basis @ m.dq)
        x, v = deformed(X, u, du, m)
        data = {"displacement": u, "velocity": v}
        if stress is not None:
            sigma = stress @ m.q
            data.update({f"stress_{c}": sigma[:, i] for i, c in enumerate(STRESS)})
            data["von_mises"] = von_mises(sigma)
        yield x, data


def _line_frames(positions):
    """(points, point data) per stored configuration of a body drawn through its nodal positions
    (a planar body's in z = 0)."""
    ref = np.asarray(positions[0])
    pad = np.zeros((ref.shape[0], 3 - ref.shape[1]))
    for pos in positions:
        yield np.hstack([np.asarray(pos), pad]), {"displacement": np.hstack([np.asarray(pos) - ref, pad])}


def write_xdmf(result_path, problem, recorder) -> list:
    """One XDMF time series per body with stored configurations; the paths written."""
    written = []
    for body in problem.bodies:
        times, states = recorder.configuration_states[body.name]
        if not times:
            continue
        mesh = read_mesh(body.body) if getattr(body, "body", None) is not None and hasattr(body, "coords") else None
        if mesh is not None:
            cells, topology, frames = mesh.cells, TOPOLOGY[mesh.cell_type], _solid_frames(body, states)
        else:
            positions = recorder.configurations[body.name][1]
            n = np.asarray(positions[0]).shape[0]
            if n == 0:  # a rigid body without an outline: nothing to draw
                continue
            cells = np.column_stack([np.arange(n - 1), np.arange(1, n)]) if n > 1 else np.zeros((1, 1), dtype=int)
            topology, frames = ("Polyline" if n > 1 else "Polyvertex"), _line_frames(positions)
        path = Path(result_path).with_suffix(f".{body.name}.xdmf").resolve()
        _write_series(path, body.name, topology, cells, times, frames)
        written.append(path)
    return written


def _item(h5_name, where, array) -> str:
    kind = "Int" if array.dtype.kind in "iu" else "Float"
    dims = " ".join(str(d) for d in array.shape)
    return (f'<DataItem Dimensions="{dims}" NumberType="{kind}" Precision="{array.dtype.itemsize}" '
            f'Format="HDF">{h5_name}:{where}</DataItem>')


def _write_series(path: Path, name, topology, cells, times, frames):
    """The XDMF file at ``path`` and its HDF5 companion, each written atomically: a temporal
    collection of grids sharing the cells, each with its own points and point data (fields as
    float32, positions as float64)."""
    h5_path = path.with_suffix(".h5")
    cells = np.asarray(cells, dtype=np.int64)
    grids = []
    with replacing(h5_path) as tmp, h5py.File(tmp, "w", locking=False) as f:  # replacing holds the lock
        f["cells"] = cells
        topo = (f'<Topology TopologyType="{topology}" NumberOfElements="{cells.shape[0]}"'
                + (f' NodesPerElement="{cells.shape[1]}"' if topology.startswith("Poly") else "")
                + f">{_item(h5_path.name, '/cells', cells)}</Topology>")
        for k, (t, (points, data)) in enumerate(zip(times, frames)):
            g = f.create_group(f"steps/{k}")
            g["points"] = np.asarray(points, dtype=np.float64)
            attrs = []
            for key, value in data.items():
                g[key] = np.asarray(value, dtype=np.float32)
                kind = "Vector" if g[key].ndim == 2 else "Scalar"
                attrs.append(f'<Attribute Name="{key}" AttributeType="{kind}" Center="Node">'
                             f"{_item(h5_path.name, f'/steps/{k}/{key}', g[key])}</Attribute>")
            g.attrs["time"] = float(t)
            grids.append(f'<Grid Name="{name}" GridType="Uniform"><Time Value="{float(t)!r}"/>{topo}'
                         f'<Geometry GeometryType="XYZ">{_item(h5_path.name, f"/steps/{k}/points", g["points"])}'
                         f"</Geometry>{''.join(attrs)}</Grid>")
    text = ('<?xml version="1.0"?>\n<Xdmf Version="3.0">\n<Domain>\n'
            f'<Grid Name="{name}" GridType="Collection" CollectionType="Temporal">\n'
            + "\n".join(grids) + "\n</Grid>\n</Domain>\n</Xdmf>\n")
    with replacing(path) as tmp:
        Path(tmp).write_text(text)
