"""A scene's missing body file names how that file is made (stepper.scene.body_files): the
solar wing's panel the commands of its ``made_by`` (kept equal to meshes.panel's by
tests/test_solar_wing.py), another spatial body the spatial generator, a planar body the planar
one. One line each; no DOLFINx needed."""
import tomllib
from pathlib import Path

import pytest

from stepper.scene.parse import parse_scene
from stepper.scene.schema import SceneError

SCENES = Path(__file__).resolve().parent.parent / "data" / "scenes"
WING = SCENES / "solar-wing.toml"


def refusal(raw, path) -> str:
    with pytest.raises(SceneError) as caught:
        parse_scene(raw, path)
    text = str(caught.value)
    assert "\n" not in text and text.count("Fix:") == 1, text
    return text


def test_the_solar_wing_names_the_commands_that_make_its_panel(tmp_path):
    raw = tomllib.loads(WING.read_text())
    text = refusal(raw, tmp_path / WING.name)  # its folder has no panel file
    made_by = raw["bodies"][1]["made_by"]
    assert "key 'bodies[1].body_file'" in text and "solar-wing-panel.h5: file: does not exist" in text, text
    assert f"Fix: make it with `{made_by}` (its bodies[1].made_by)" in text and "paper-beam" not in text, text


def test_a_missing_body_file_without_made_by_names_its_kinematics_generator(tmp_path):
    spatial = {"units": "SI", "solver": {"method": "ffr", "dt": 1e-3, "duration": 0.01},
               "bodies": [{"name": "bus", "kind": "rigid", "mass": 1.0, "inertia": [1.0, 1.0, 1.0]},
                          {"name": "beam", "kind": "flexible", "body_file": "beam.h5"}]}
    text = refusal(spatial, tmp_path / "spatial.toml")
    assert "Fix: make it with `fibs irf paper-beam --model beam3d --out FILE`" in text, text
    planar = {"units": "SI", "solver": {"method": "ffr", "dt": 1e-3, "duration": 0.01},
              "bodies": [{"name": "beam", "kind": "flexible", "body_file": "beam.h5"}]}
    text = refusal(planar, tmp_path / "planar.toml")
    assert "Fix: make it with `fibs irf paper-beam --out FILE`" in text and "beam3d" not in text, text


def test_made_by_is_a_flexible_body_files_key(tmp_path):
    raw = tomllib.loads(WING.read_text())
    raw["bodies"][0]["made_by"] = "fibs irf ..."
    text = refusal(raw, tmp_path / WING.name)
    assert "key 'bodies[0].made_by': does not apply to kind 'rigid'" in text, text
