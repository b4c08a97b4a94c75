#!/usr/bin/env python3
"""The craig-bampton reduction of a jointed solid against the full solid (issue 24, acceptance
4; docs/accuracy.md): the lowest frequencies as the number of fixed-interface modes m grows.

    python benchmarks/jointed_solid.py --out DIR [--panel-size 0.055] [--modes 3,6,12,24,48]

- bar: 0.3 x 0.01 x 0.02 m (Gmsh box), rigid interfaces at both ends, held clamped at x = 0;
  the full model is the solid with the same rigid faces (all its dofs), also against the spatial
  Timoshenko beam (irf_gen.spatial_beam_model) and Euler-Bernoulli;
- panel: the solar-wing panel 2.0 x 1.0 x 0.02 m, aluminium (E 70 GPa, nu 0.33, rho 2700), from
  a STEP file written by Gmsh's OpenCASCADE kernel; hinge edge face rigid (clamped), tip face
  averaged (a sensor point): the full model is the solid clamped on its rigid hinge face;
- the two families on the panel with both faces averaged: craig-bampton against modal with
  static correction (the held structure's modes plus residual attachment modes of unit loads on
  both faces), with the tip point free (the modal member's held modes are then exact) and with
  it held (a stiff joint there: craig-bampton's fixed-interface modes are then exact).
Full models: SLEPc shift-invert (irf_gen.sparse_modes). Writes DIR/jointed_solid.json and
prints the tables docs/accuracy.md quotes.
"""
import argparse
import math
import sys
import time
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import log, machine, write_json  # noqa: E402

MATERIAL = {"E": 70e9, "rho": 2700.0, "nu": 0.33}
COMPARED = 6  # frequencies in the tables


def hz(w2) -> np.ndarray:
    return np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi)


def ritz_hz(model, T, held_rows=None) -> np.ndarray:
    """Frequencies of the Ritz model on T, with the rows ``held_rows`` @ T q = 0 imposed."""
    from irf_gen.reference_conditions import constrained_basis

    if held_rows is not None:
        T = T @ constrained_basis(np.asarray(held_rows @ T)).toarray()
    K, M = T.T @ model.stiffness_times(T), T.T @ (model.M @ T)
    return hz(sl.eigh((K + K.T) / 2, (M + M.T) / 2, eigvals_only=True))[:COMPARED]


def full_hz(model, fixed: list, free: list) -> np.ndarray:
    """The full solid's lowest frequencies, the interfaces ``fixed`` held, ``free`` ones carrying
    their kind only (a rigid face moves rigidly): the fixed-interface basis plus the free faces'
    unit fields span every admissible field."""
    from irf_gen.reduction.craig_bampton import fixed_interface, fixed_interface_modes

    B, P = fixed_interface(model, fixed + free)
    basis = sp.hstack([B, sp.csr_matrix(P[:, 6 * len(fixed):])]).tocsr()
    return hz(fixed_interface_modes(model, basis, COMPARED)[0])


def sweep(model, reference, modes, basis="craig-bampton", static_correction=False, held_rows=None) -> dict:
    from irf_gen.held import hold
    from irf_gen.reduction import reduction

    held = hold(model, reference)
    rows = {}
    for m in modes:
        start = time.perf_counter()
        red = reduction(held, m, basis, static_correction, spatial=True)
        rows[m] = {"coordinates": red.T.shape[1], "hz": ritz_hz(model, red.T, held_rows).tolist(),
                   "reduction_s": time.perf_counter() - start}
        log(f"  {basis}{' + static' if static_correction else ''} m = {m}: {rows[m]['coordinates']} coordinates, "
            + ", ".join(f"{f:.5g}" for f in rows[m]["hz"]))
    return rows


def bar_case(folder: Path, size: float, modes) -> dict:
    from irf_gen.held import hold
    from irf_gen.sections import rectangular
    from irf_gen.spatial_beam_model import spatial_beam_model
    from irf_gen.user_mesh import MeshBody, mesh_model
    from meshes.panel import panel_mesh

    L, thin, wide = 0.3, 0.01, 0.02
    msh = panel_mesh(L, wide, thin, size, folder / "bar.msh")
    model = mesh_model(MeshBody(msh, MATERIAL, "clamped", frame="hinge", kinds={"hinge": "rigid", "tip": "rigid"}))
    log(f"bar: {model.n_dofs} dofs")
    beam = hold(spatial_beam_model(L, rectangular(thin, wide, MATERIAL["nu"]), MATERIAL["E"], MATERIAL["rho"],
                                   MATERIAL["nu"], elements=120), "clamped")
    c = math.sqrt(MATERIAL["E"] / (12 * MATERIAL["rho"])) / (2 * math.pi * L**2)
    eb = sorted(b**2 * c * side for b in (1.8751040687, 4.6940911330, 7.8547574382) for side in (thin, wide))
    return {"dofs": model.n_dofs, "element_size": size, "full_hz": full_hz(model, ["hinge"], ["tip"]).tolist(),
            "beam3d_hz": hz(beam.lowest_modes(COMPARED)[0]).tolist(), "euler_bernoulli_hz": eb[:COMPARED],
            "craig_bampton": sweep(model, "clamped", modes)}


def panel_model(folder: Path, size: float, kinds: dict):
    from irf_gen.user_mesh import MeshBody, mesh_model
    from meshes.geometry_file import mesh_geometry
    from meshes.panel import panel_step

    step = panel_step(2.0, 1.0, 0.02, folder / "panel.step")
    msh = mesh_geometry(step, size, ["hinge=x=0", "tip=x=2.0"], folder / "panel.msh", 2)
    # the tip is end b too: modal's static correction loads both ends
    return mesh_model(MeshBody(msh, MATERIAL, "clamped", frame="hinge", roller="tip", kinds=kinds, source=step))


def panel_case(folder: Path, size: float, modes) -> dict:
    from irf_gen.interfaces import face, point_map

    start = time.perf_counter()
    model = panel_model(folder, size, {"hinge": "rigid", "tip": "averaged"})
    log(f"panel: {model.n_dofs} dofs, {time.perf_counter() - start:.1f} s mesh and assembly")
    out = {"dofs": model.n_dofs, "element_size": size, "full_hz": full_hz(model, ["hinge"], ["tip"]).tolist(),
           "craig_bampton": sweep(model, "clamped", modes)}
    log("panel, both faces averaged: the two families")
    model = panel_model(folder, size, {"hinge": "averaged", "tip": "averaged"})
    tip = point_map(model, *face(model, "tip"))[1]
    out["families"] = {
        "tip free": {"full_hz": full_hz(model, ["hinge"], ["tip"]).tolist(),
                     "craig_bampton": sweep(model, "clamped", modes),
                     "modal_static": sweep(model, "clamped", modes, "modal", True)},
        "tip held": {"full_hz": full_hz(model, ["hinge", "tip"], []).tolist(),
                     "craig_bampton": sweep(model, "clamped", modes, held_rows=tip),
                     "modal_static": sweep(model, "clamped", modes, "modal", True, held_rows=tip)}}
    return out


def error_table(title: str, full, rows: dict) -> str:
    full = np.array(full)
    lines = [f"{title}", "| m | coordinates | " + " | ".join(f"f{i + 1}" for i in range(full.size)) + " |",
             "|---|---|" + "---|" * full.size,
             "| full (Hz) | | " + " | ".join(f"{f:.5g}" for f in full) + " |"]
    for m, row in rows.items():
        found = np.full(full.size, np.nan)  # a reduction with fewer coordinates than the table's columns
        found[:len(row["hz"][:full.size])] = row["hz"][:full.size]
        lines.append(f"| {m} | {row['coordinates']} | " + " | ".join("-" if np.isnan(e) else f"{e:.2e}"
                                                                     for e in found / full - 1) + " |")
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--bar-size", type=float, default=0.005, help="m (default 0.005)")
    p.add_argument("--panel-size", type=float, default=0.055, help="m (default 0.055: about 30k dofs)")
    p.add_argument("--modes", default="3,6,12,24,48")
    a = p.parse_args()
    modes = [int(m) for m in a.modes.split(",")]
    with TemporaryDirectory() as tmp:
        data = {"machine": machine(), "bar": bar_case(Path(tmp), a.bar_size, modes),
                "panel": panel_case(Path(tmp), a.panel_size, modes)}
    write_json(a.out / "jointed_solid.json", data)
    bar, panel = data["bar"], data["panel"]
    print(error_table(f"bar, {bar['dofs']} dofs, rigid ends, clamped at x = 0: relative error of craig-bampton",
                      bar["full_hz"], bar["craig_bampton"]))
    print("| spatial beam (Hz) | | " + " | ".join(f"{f:.5g}" for f in bar["beam3d_hz"]) + " |")
    print("| Euler-Bernoulli (Hz) | | " + " | ".join(f"{f:.5g}" for f in bar["euler_bernoulli_hz"]) + " |")
    print()
    print(error_table(f"panel, {panel['dofs']} dofs, rigid hinge (clamped), averaged tip: craig-bampton",
                      panel["full_hz"], panel["craig_bampton"]))
    for case, fam in panel["families"].items():
        for name in ("craig_bampton", "modal_static"):
            print()
            print(error_table(f"panel, both faces averaged, {case}: {name}", fam["full_hz"], fam[name]))


if __name__ == "__main__":
    main()
