"""Issue 13's and issue 26's body-file reproducers: every damaged or inconsistent file is
refused by read_body (or, for IRF samples a run may not read, by `fibs info`) with a
BodyFileError naming the file and the dataset or attribute; old files without checksums still
load, with a warning, and their attributes are checked against what the data say."""
import dataclasses
import shutil
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest

from fibs.cli import main
from stepper.io.body_file import BodyFileError, BodyFileWarning, load_irf, read_body
from stepper.io.h5io import SEAL_SIZE, check_seal, seal, write_array

pytestmark = pytest.mark.dolfinx
OLD = Path(__file__).parent / "data" / "coupler-8el-k5-before-checksums.h5"  # a file written before checksums


@pytest.fixture(scope="module")
def good_file(tmp_path_factory):
    from fibs.presets import PAPER_COUPLER, build_fe_model
    from irf_gen.body_builder import IRFSettings, MeasuredSettings, build_body, write_body_file

    model = build_fe_model(dataclasses.replace(PAPER_COUPLER, elements=4))
    body = build_body(model, "pinned-roller", IRFSettings(dt=1e-4, duration=0.003), reduce_k=3,
                      measured=MeasuredSettings(coordinates="reduction", snr_db=40.0, seed=1))
    return write_body_file(tmp_path_factory.mktemp("checks") / "small.h5", body)


@pytest.fixture
def copy(good_file, tmp_path):
    path = tmp_path / "edited.h5"
    shutil.copyfile(good_file, path)
    return path


def refused(path, *words):
    with pytest.raises(BodyFileError) as info:
        b = read_body(path)
        for name in b.sets:  # the IRFs too: they are read lazily
            load_irf(b, name)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "Fix:" in message, message
    for w in words:
        assert w in message, (w, message)
    return message


def edit(path, change):
    with h5py.File(path, "r+") as f:
        change(f)
    seal(path)  # an intended edit: the content checks must catch it, not the seal


def replace(f, name, data):
    """A dataset rewritten with its checksum, as the writer would (only the content is wrong)."""
    attrs = {k: v for k, v in f[name].attrs.items() if k != "crc32"}
    del f[name]
    write_array(f, name, data, **attrs)


def test_the_good_file_is_sealed_and_loads_without_warning(good_file):
    assert check_seal(good_file)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        b = read_body(good_file)
        b.close()


def test_an_old_file_without_checksums_loads_with_a_warning():
    with pytest.warns(BodyFileWarning, match="no checksums.*Fix: regenerate"):
        b = read_body(OLD)
    assert b.coordinates("full").n == 24
    b.close()


@pytest.mark.parametrize("key,shown", [("code_version", "code (not recorded)"), ("created", "created (not recorded)"),
                                       ("mesh_hash", "sha256 (not recorded)"), ("material", "material (not recorded)"),
                                       ("name", "body '(unnamed)'"), ("command", "provenance: code 0.1.0")])
def test_info_without_an_optional_provenance_attribute(copy, key, shown, capsys):
    edit(copy, lambda f: f.attrs.__delitem__(key))
    assert main(["info", str(copy)]) == 0
    assert shown in capsys.readouterr().out


@pytest.mark.parametrize("key,value,words", [
    ("mass", 0.0, ("'mass'", "> 0")), ("mass", -1.0, ("'mass'",)), ("length", np.nan, ("'length'",)),
    ("length", -0.3, ("'length'",)), ("model", "shell", ("'model'", "beam, solid")),
    ("reference_conditions", "free", ("'reference_conditions'", "pinned-roller")), ("mass", "heavy", ("'mass'",)),
    ("version", 1.5, ("'version'", "integer")),
])
def test_root_attribute_values(copy, key, value, words):
    edit(copy, lambda f: f.attrs.__setitem__(key, value))
    refused(copy, *words)


@pytest.mark.parametrize("name,data,words", [
    ("matrices/M_ff", lambda a: np.zeros_like(a), ("matrices/M_ff", "positive definite")),
    ("matrices/M_ff", lambda a: a.astype(complex), ("matrices/M_ff", "complex128")),
    ("reduction/matrices/K_ff", lambda a: -a, ("reduction/matrices/K_ff", "positive definite")),
    ("dofs/node", lambda a: a + 100, ("dofs/node", "outside")),
    ("dofs/component", lambda a: a.astype(float), ("dofs/component", "integer")),
    ("modal/frequencies_hz", lambda a: a[:-1], ("modal/frequencies_hz", "shape")),
    ("reduction/stations", lambda a: a[::-1], ("reduction/stations", "increasing")),
    ("reduction/stations", lambda a: np.append(a, 1.0), ("reduction/stations", "shape")),
    ("basis/indices", lambda a: a + 1000, ("basis", "not a valid CSR")),
    ("inertia/I02", lambda a: -a, ("inertia/I02", "> 0")),
])
def test_dataset_contents(copy, name, data, words):
    edit(copy, lambda f: replace(f, name, data(f[name][()])))
    refused(copy, *words)


def test_deleted_stations_or_irf_attribute(copy):
    edit(copy, lambda f: f.__delitem__("reduction/stations"))
    refused(copy, "reduction/stations", "missing")


@pytest.mark.parametrize("change,words", [
    (lambda f: f["irf/H"].attrs.__setitem__("method", "guess"), ("irf/H", "'guess'")),
    (lambda f: f["measured/irf/H"].attrs.__setitem__("coordinates", "elsewhere"), ("measured/irf/H",)),
    (lambda f: f["reduction"].attrs.__setitem__("k", 7), ("/reduction", "'k'")),
])
def test_enumerated_and_count_attributes(copy, change, words):
    edit(copy, change)
    refused(copy, *words)


def test_a_dataset_without_checksum_in_a_checksummed_file(copy):
    def plain(f):
        data = f["inertia/S2"][()]
        del f["inertia/S2"]
        f["inertia/S2"] = data

    edit(copy, plain)
    refused(copy, "inertia/S2", "no checksum")


@pytest.mark.parametrize("where", ["seal", "middle", "end"])
def test_zeroed_or_flipped_bytes_are_refused(copy, where):
    data = bytearray(copy.read_bytes())
    at = {"seal": 20, "middle": len(data) // 2, "end": len(data) - 40}[where]
    data[at:at + 16] = bytes(16)
    data[at - 10] ^= 0x10
    copy.write_bytes(bytes(data))
    refused(copy, "file")


def test_fletcher32_catches_a_flip_inside_a_chunk_even_when_resealed(copy):
    """Behind the seal, every dataset's own checksum: a flip in the IRF chunk's bytes."""
    with h5py.File(copy, "r") as f:
        offset = f["irf/H"].id.get_chunk_info(0).byte_offset + SEAL_SIZE  # HDF5 addresses start after the user block
    data = bytearray(copy.read_bytes())
    data[offset + 64] ^= 0x01
    copy.write_bytes(bytes(data))
    seal(copy)
    refused(copy, "irf/H", "damaged")


def test_a_removed_seal_is_refused(copy):
    data = copy.read_bytes()
    with h5py.File(copy.with_name("plain.h5"), "w"):  # an unsealed file has the HDF5 signature first
        pass
    signature = copy.with_name("plain.h5").read_bytes()[:8]
    copy.write_bytes(data[:SEAL_SIZE].replace(data[:8], signature, 1) + data[SEAL_SIZE:])
    refused(copy, "file")


@pytest.mark.parametrize("name,data,words", [
    ("nodes/coordinates", lambda a: np.vstack([a, a[-1:]]), ("dofs/node", "of the 6 nodes")),
    ("dofs/component", lambda a: np.where(np.arange(a.size) == 1, 0, a), ("dofs/component", "repeats")),
])
def test_the_dof_map_covers_every_node_once(copy, name, data, words):
    edit(copy, lambda f: replace(f, name, data(f[name][()])))
    refused(copy, *words)


# --- issue 26 -------------------------------------------------------------------------------
def one_line_refusal(capsys, argv, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("fibs: error: ") and err.count("\n") == 1 and err.count("Fix:") == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in err, (w, err)
    return err


@pytest.fixture
def legacy(tmp_path):
    """A copy of the bundled coupler: written before seals and checksums (attributes edited
    in place go unnoticed by any checksum; only the data can contradict them)."""
    path = tmp_path / "legacy.h5"
    shutil.copyfile(OLD, path)
    return path


def commands(path, tmp_path):
    """info, run (the default ibs) and run --method ffr on the body file: each must refuse it."""
    run = ["run", "paper-slider-crank", "--body-file", str(path), "--duration", "0.001", "--out",
           str(tmp_path / "r.h5")]
    return [["info", str(path)], run, run + ["--method", "ffr"]]


@pytest.mark.filterwarnings("ignore::stepper.io.body_file.BodyFileWarning")
@pytest.mark.parametrize("where,changes,words", [
    ("/", {"version": 2}, ("root attribute 'version'", "is 2", "dense full set, which version 1 describes")),
    ("/", {"model": "solid"}, ("root attribute 'model'", "all lie on the x axis")),
    ("/", {"length": 3.0}, ("root attribute 'length'", "is 3 m", "x = 0 to 0.3 m")),
    ("/", {"mass": 2 * 0.0667557022961295}, ("root attribute 'mass'", "0.0667557 kg")),
    ("reduction/irf/H", {"newmark_beta": 0.3}, ("reduction/irf/H", "newmark_beta 0.3", "beta = 0.25")),
    ("reduction/irf/H", {"dt": 2e-4}, ("reduction/irf/H", "dt = 0.0002 s", "duration says 0.1 s")),
    ("reduction/irf/H", {"dt": 2e-4, "duration": 0.2}, ("reduction/irf/H", "dt = 0.0002 s", "differs from dt/2")),
])
def test_legacy_attributes_are_checked_against_the_data(legacy, tmp_path, capsys, where, changes, words):
    with h5py.File(legacy, "r+") as f:
        f[where].attrs.update(changes)
    for argv in commands(legacy, tmp_path):
        one_line_refusal(capsys, argv, str(legacy), *words)
        assert not (tmp_path / "r.h5").exists()


@pytest.mark.filterwarnings("ignore::stepper.io.body_file.BodyFileWarning")
def test_the_unedited_legacy_file_passes_the_same_commands(legacy, tmp_path, capsys):
    for argv in commands(legacy, tmp_path)[:2]:
        assert main(argv) == 0, capsys.readouterr().err


@pytest.mark.parametrize("name,change,words", [
    ("reduction/irf/H", lambda H: np.where(np.arange(H.shape[2]) == H.shape[2] - 1, np.nan, H), ("NaN or Inf",)),
    ("reduction/irf/H", lambda H: np.where(np.arange(H.shape[2]) == H.shape[2] - 1, np.inf, H), ("NaN or Inf",)),
    ("measured/irf/H", lambda H: np.where(np.arange(H.shape[2]) == 3, np.nan, H), ("NaN or Inf",)),
    ("measured/irf/H", lambda H: np.zeros_like(H), ("all zeros",)),
    ("reduction/irf/H", lambda H: H[:, :, :-1], ("has 30 samples", "duration says 0.003 s")),
    ("irf/H", lambda H: np.zeros_like(H), ("is zero at lag 1",)),
])
def test_info_reads_every_irf_sample(copy, capsys, name, change, words):
    """`fibs info` is where a user checks a file: IRF samples a short run would never read
    (its last ones, the measured IRF) are read there."""
    edit(copy, lambda f: replace(f, name, change(f[name][()])))
    one_line_refusal(capsys, ["info", str(copy)], str(copy), f"dataset {name}", *words)


def test_seal_messages_say_what_happened(copy, capsys):
    data = copy.read_bytes()
    copy.write_bytes(data[:len(data) // 2])
    one_line_refusal(capsys, ["info", str(copy)], "is truncated", f"{len(data) // 2 - SEAL_SIZE} of the "
                     f"{len(data) - SEAL_SIZE} bytes")
    copy.write_bytes(data[:100])
    one_line_refusal(capsys, ["info", str(copy)], "is truncated: 100 bytes")
    changed = bytearray(data)
    changed[-10] ^= 1
    copy.write_bytes(bytes(changed))
    err = one_line_refusal(capsys, ["info", str(copy)], "has changed since it was written")
    assert "stepper." not in err and "seal(" not in err
    with pytest.warns(BodyFileWarning) as record:
        read_body(OLD).close()
    assert "issue" not in str(record[0].message)


def test_a_generated_body_that_fails_its_checks_is_never_written(good_file, tmp_path):
    """The writer reads its file back before it takes the name: NaN from extreme inputs (rho =
    1e-308 gave them) leave no file, so a cache never holds one."""
    from fibs.presets import PAPER_COUPLER, build_fe_model
    from irf_gen.body_builder import IRFSettings, build_body, write_body_file

    body = build_body(build_fe_model(dataclasses.replace(PAPER_COUPLER, elements=4)), "pinned-roller",
                      IRFSettings(dt=1e-4, duration=0.003))
    body["full"]["I03"][0] = np.nan
    with pytest.raises(BodyFileError, match="inertia/I03: contains NaN or Inf, in the body as generated.*Fix: give"):
        write_body_file(tmp_path / "b.h5", body)
    assert list(tmp_path.iterdir()) == []


def test_a_scene_blames_its_generation_inputs_and_caches_nothing(tmp_path, monkeypatch):
    import irf_gen.body_builder as builder
    from fibs.body_sources import scene_generator
    from stepper.scene.parse import SceneError, load_scene

    build = builder.build_body

    def nan_body(*args, **kwargs):
        body = build(*args, **kwargs)
        body["full"]["M_ff"][0, 0] = np.nan
        return body

    monkeypatch.setattr(builder, "build_body", nan_body)
    monkeypatch.setenv("FIBS_CACHE", str(tmp_path / "cache"))
    scene = tmp_path / "s.toml"
    scene.write_text('[solver]\nmethod = "ffr"\ndt = 1e-4\nduration = 0.001\n[[bodies]]\nname = "rod"\nkind = '
                     '"flexible"\n[bodies.generate]\nlength = 0.3\nradius = 3e-3\nE = 200e9\nrho = 7870.0\n'
                     'elements = 4\n')
    with pytest.raises(SceneError, match=r"key 'bodies\[0\].generate': gives a body that fails its checks "
                                         r"\(dataset matrices/M_ff: contains NaN"):
        load_scene(scene, scene_generator)
    assert [p.name for p in (tmp_path / "cache").iterdir()] == []


def test_a_non_finite_realization_is_named_not_numpy_s_words(copy):
    """numpy's "Array must not contain infs or NaNs" came through from the realization's
    eigenvalues: the reader names the dataset instead."""
    from irf_gen.identify import identify_body_file
    from stepper.solve.realization import identified_realization

    identify_body_file(copy, 4)
    edit(copy, lambda f: replace(f, "measured/realization/A", np.full_like(f["measured/realization/A"][()], np.nan)))
    body = read_body(copy)
    with pytest.raises(BodyFileError, match="measured/realization/A: is not a finite real matrix.*Fix:") as info:
        identified_realization(body, "reduction")
    body.close()
    assert "infs or NaNs" not in str(info.value)
