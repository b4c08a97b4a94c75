"""`fibs compare` (and so `make demo`) says what a run's motion shows of a choice the comparison
made itself, the linear baseline's stretch (the paper's Fig. 3), as a note in its table and
summary: no warning the user cannot act on. What the motion says of the user's own scene (an
effect it leaves out) stays a warning (issue 25, item 6)."""
import json

from fibs.cli import main

# the paper beam hit at its tip by Eq. 29's pulse and pulled along its axis by 20 N, on a coarse
# mesh, without geometric stiffening: the linear model turns by about 0.5 rad in 0.2 s, and the
# pull's load ratio (K_G against K_ff) is beyond the advisor's 1e-2
SCENE = """
units = "SI"
effects = ["floating_frame", "elasticity", "centrifugal", "coriolis"]
[solver]
method = "ffr"
dt = 5e-4
duration = 0.2
[[bodies]]
name = "beam"
kind = "flexible"
  [bodies.generate]
  model = "beam"
  length = 1.0
  radius = 5e-3
  E = 70e9
  rho = 2780.0
  nu = 0.33
  elements = 8
  reference_conditions = "pinned-roller"
[[loads]]
name = "pulse"
body = "beam"
point = [1.0, 0.0]
direction = [0.0, 1.0]
magnitude = { kind = "triangle", peak = 10.0, rise = 0.01 }
[[loads]]
name = "pull"
body = "beam"
point = [1.0, 0.0]
direction = [1.0, 0.0]
magnitude = { kind = "step", value = 20.0 }
[[sensors]]
name = "tip"
body = "beam"
point = [1.0, 0.0]
"""


def test_the_linear_baseline_is_a_note_and_the_scene_s_own_advice_a_warning(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("FIBS_CACHE", str(tmp_path / "cache"))
    scene = tmp_path / "pulled.toml"
    scene.write_text(SCENE)
    assert main(["compare", str(scene), "--json", str(tmp_path / "s.json"), "--plots", str(tmp_path / "plots"),
                 "--sweep", "4", "--nodes", "4"]) == 0
    summary = json.loads((tmp_path / "s.json").read_text())
    notes = summary["methods"]["linear"]["notes"]
    assert len(notes) == 1 and "in the linear model (Eq. 28)" in notes[0], notes
    assert f"note (linear): {notes[0]}" in (tmp_path / "plots" / "table.txt").read_text()
    assert all("notes" not in m for name, m in summary["methods"].items() if name != "linear")
    warned = [line for line in capsys.readouterr().err.splitlines() if line.startswith("fibs: warning:")]
    assert not any("linear model" in line for line in warned), warned
    assert any("without geometric stiffening; add 'geometric_stiffening'" in line for line in warned), warned


def test_a_scene_the_linear_model_cannot_run_is_compared_without_it(tmp_path):
    """A free body that starts moving: the linear model starts at rest, so it is no baseline."""
    from fibs.compare import scene_setup

    scene = tmp_path / "moving.toml"
    scene.write_text(SCENE.replace('kind = "flexible"', 'kind = "flexible"\nangular_velocity = 1.0'))
    assert scene_setup(scene)[1] == ("ffr", "ibs", "ibs-reduced")
    scene.write_text(SCENE)
    assert scene_setup(scene)[1][-1] == "linear"
