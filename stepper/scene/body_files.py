"""A scene's body file read for one of its bodies, planar or spatial scenes alike: the reader's
refusal said as the scene key's, and a file that does not serve the scene's kinematics refused.
A missing file's fix is decided here: the commands the body's ``made_by`` key gives (a spatial
scene's; data/scenes/solar-wing.toml's panel), or the generator's for the scene's kinematics."""
from pathlib import Path

from stepper.io.body_file import Body, BodyFileError, read_body
from stepper.io.spatial_data import PLANAR, SPATIAL
from stepper.scene.schema import SceneError

REGENERATE_FOR = {PLANAR: "give a planar body file (`fibs irf` without --model beam3d)",
                  SPATIAL: "give a spatial body file (`fibs irf --model beam3d`, or a solid's with --spatial)"}
MAKE_FOR = {PLANAR: "`fibs irf paper-beam --out FILE` (or a mesh's, docs/user-meshes.md)",
            SPATIAL: "`fibs irf paper-beam --model beam3d --out FILE` (or a solid's with --spatial)"}


def read_scene_body(scene_path, where: str, file, kinematics: str, made_by: str | None = None) -> Body:
    """The body file ``file`` of the body at key ``where`` (e.g. ``bodies[0]``) of a ``kinematics``
    scene; ``made_by``: the commands that make it, named when it is missing."""
    try:
        body = read_body(file, lazy=True)  # the free matrices when used (a run reads what it uses)
    except BodyFileError as exc:
        how = f"`{made_by}` (its {where}.made_by)" if made_by else MAKE_FOR[kinematics]
        fix = exc.fix if Path(file).exists() else f"make it with {how}"
        raise SceneError(scene_path, f"{where}.body_file", exc.what, f"{fix}, or point body_file at another body "
                         "file") from None
    if kinematics not in body.kinematics:
        raise SceneError(scene_path, f"{where}.body_file", f"{file} serves {', '.join(body.kinematics)} kinematics "
                         f"only (a {body.kind} model), not a {kinematics} scene", REGENERATE_FOR[kinematics])
    return body
