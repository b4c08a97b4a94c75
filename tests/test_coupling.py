"""One coupling decision per body (issue 25, item 2): stepper.solve.coupling.couple answers
"which coordinates, which IRF source, which history" once, the scene checks make it and the
build uses the same object, so what the build would fail on is refused up front and the
realization is loaded, with its stability check (an eigvals of A), once per body."""
import numpy as np
import pytest

from fibs.cli import main
from stepper.scene.parse import SceneError, build, parse_scene
from stepper.solve.coupling import EXACT, IDENTIFIED, IRF, plan

DT, RECORD = 1e-4, 0.1  # s: the paper beam's IRF step, and a short record of its modal IRFs


@pytest.fixture(scope="module")
def modal_body(tmp_path_factory):
    """The paper beam's k = 8 reduction with exact modal IRFs (not Newmark's), no realization yet."""
    path = tmp_path_factory.mktemp("coupling") / "modal.h5"
    assert main(["irf", "paper-beam", "--method", "modal", "--reduce", "8", "--no-full-irf", "--duration",
                 str(RECORD), "--out", str(path)]) == 0
    return path


@pytest.fixture(scope="module")
def measured_body(tmp_path_factory):
    """Its measured-style IRFs at the k = 8 stations (40 dB, 500 Hz low-pass), identified."""
    path = tmp_path_factory.mktemp("coupling") / "measured.h5"
    assert main(["irf", "paper-beam", "--reduce", "8", "--no-full-irf", "--duration", str(RECORD), "--measured",
                 "--measured-on", "reduction", "--measured-snr", "40", "--measured-lowpass", "500",
                 "--out", str(path)]) == 0
    assert main(["identify", str(path), "--order", "26"]) == 0
    return path


def recursive_scene(body_file, source="computed"):
    return {"solver": {"method": "ibs-reduced", "dt": DT, "duration": 0.01, "history": "recursive", "irf": source},
            "effects": ["floating_frame", "elasticity", "centrifugal", "coriolis"],
            "bodies": [{"name": "beam", "kind": "flexible", "body_file": str(body_file)}],
            "loads": [{"name": "pulse", "body": "beam", "point": [1.0, 0.0], "direction": [0.0, 1.0],
                       "magnitude": {"kind": "triangle", "peak": 10.0, "rise": 0.01}}]}


def test_the_rule_names_what_each_history_sums():
    """auto: Newmark IRFs through their exact realization, others convolved as stored; recursive
    on IRFs that are not Newmark's goes through the realization `fibs identify` stored."""
    assert plan("ibs", "auto") == ("full", "recursive", EXACT)
    assert plan("ibs-reduced", "auto", "computed", "modal") == ("reduction", "partitioned", IRF)
    assert plan("ibs-reduced", "recursive", "computed", "modal").kernel == IDENTIFIED
    assert plan("ibs", "recursive", "measured", "newmark").kernel == IDENTIFIED
    assert plan("ibs", "direct").kernel == IRF and plan("ffr-reduced", "recursive") == ("reduction", None, None)


def test_modal_irfs_with_the_recursive_history_are_refused_by_the_scene_checks(modal_body, tmp_path):
    """Before any build: one line naming the scene key, the missing group and the command that makes it."""
    with pytest.raises(SceneError) as info:
        parse_scene(recursive_scene(modal_body), tmp_path / "s.toml")
    message = str(info.value)
    assert "\n" not in message and "key 'solver.history'" in message, message
    assert "/reduction/irf/realization: is missing" in message and "fibs identify" in message, message
    assert "--irf computed" in message and "partitioned" in message, message


@pytest.mark.parametrize("source", ["computed", "measured"])
def test_the_realization_is_loaded_and_checked_once_per_body(source, modal_body, measured_body, tmp_path,
                                                             monkeypatch):
    """With the realization identified (from modal or from measured IRFs), one scene's checks and
    build compute its eigvals once (the measured one twice before: at the check and at the build),
    and the build couples the body through the very realization the checks loaded."""
    identified = tmp_path / "identified.h5"
    identified.write_bytes((modal_body if source == "computed" else measured_body).read_bytes())
    if source == "computed":
        assert main(["identify", str(identified), "--irf", "computed", "--order", "26"]) == 0
    calls = []
    eigvals = np.linalg.eigvals
    monkeypatch.setattr(np.linalg, "eigvals", lambda A: calls.append(A.shape) or eigvals(A))
    scene = parse_scene(recursive_scene(identified, source), tmp_path / "s.toml")
    problem, _ = build(scene)
    assert len(calls) == 1, calls
    coupling = scene.couplings["beam"]
    assert (coupling.coordinates, coupling.source, coupling.history, coupling.kernel) == (
        "reduction", source, "recursive", IDENTIFIED)
    assert problem.coordinates[0].kernel is coupling.realization
