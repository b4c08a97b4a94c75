"""Issue 13's body-file reproducers: every damaged or inconsistent file is refused by
read_body with a BodyFileError naming the file and the dataset or attribute; old files
without checksums still load, with a warning."""
import dataclasses
import shutil
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest

from fibs.cli import main
from stepper.body_file import BodyFileError, BodyFileWarning, load_irf, read_body
from stepper.h5io import SEAL_SIZE, atomic_h5, check_seal, remove_stale_partials, seal, write_array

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


def test_stale_partial_files_of_dead_writers_are_removed(tmp_path):
    target = tmp_path / "r.h5"
    dead = tmp_path / ".r.h5.partial-999999999"  # beyond pid_max: no such process
    alive = tmp_path / f".r.h5.partial-{__import__('os').getppid()}"
    other = tmp_path / ".other.h5.partial-999999999"
    for p in (dead, alive, other):
        p.write_bytes(b"x" * 100)
    with atomic_h5(target) as f:
        f["x"] = 1.0
    assert not dead.exists() and alive.exists() and other.exists() and target.exists()
    assert remove_stale_partials(tmp_path / "other.h5") == [str(other)]


@pytest.mark.parametrize("name,data,words", [
    ("nodes/coordinates", lambda a: np.vstack([a, a[-1:]]), ("dofs/node", "of the 6 nodes")),
    ("dofs/component", lambda a: np.where(np.arange(a.size) == 1, 0, a), ("dofs/component", "repeats")),
])
def test_the_dof_map_covers_every_node_once(copy, name, data, words):
    edit(copy, lambda f: replace(f, name, data(f[name][()])))
    refused(copy, *words)
