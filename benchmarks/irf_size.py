#!/usr/bin/env python3
"""Size and generation/write/read times of the paper beam's body files (41 elements, 123
elastic dofs, dt = 1e-4 s over 0.8 s), and the peak memory of a full-IRF ibs run's setup.

Two body files, the two the cache of fibs.presets.cached_body holds for the demo:
  full     full-set IRFs (the ``ibs`` method), 123 x 123 x 8001 doubles;
  reduced  k = 5 reduction with IRFs for the reduced set only (``ibs-reduced``).
Each is generated with irf_gen.body_builder.build_body, written with write_body_file and
read back with stepper.io.body_file.read_body + load_irf. Reads come from the page cache
(the file was just written), so they measure HDF5 and copying, not the disk.

The peak memory (ru_maxrss) of loading the full IRF and building the PartitionedHistory an
ibs run of the IRF's length needs is measured in a fresh child process, so that generation
does not count.

    benchmarks/irf_size.py --out DIR [--quick] [--keep-files]

writes DIR/irf_size.json; the body files go to a temporary folder (removed unless --keep-files).
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import log, machine, write_json  # noqa: E402

BYTES_PER_DOUBLE = 8
QUICK_DURATION = 0.05  # s


def ru_maxrss_bytes() -> int:
    """Peak resident set size by getrusage (KiB on Linux). Linux carries the parent's peak
    over fork and exec into a child's value, and it cannot be reset: see peak_rss_bytes."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _status_bytes(key: str) -> int | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def peak_rss_bytes() -> int:
    """Peak resident set size of this process image (VmHWM), resettable by reset_peak_rss."""
    return _status_bytes("VmHWM") or ru_maxrss_bytes()


def rss_bytes() -> int:
    return _status_bytes("VmRSS") or 0


def reset_peak_rss() -> None:
    """Hand freed memory back to the OS, then set VmHWM to the current RSS (Linux >= 4.0), so
    the next stage's peak is its own. The trim matters: once DOLFINx (OpenMPI) is imported,
    glibc keeps freed large arrays mapped, and RSS stays at the largest peak so far."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        pass


def body_file_record(path: Path, coordinates: str) -> dict:
    """Open, read the IRF of ``coordinates`` into memory, and report sizes and times."""
    from stepper.io.body_file import load_irf, read_body

    t0 = time.perf_counter()
    body = read_body(path)
    t1 = time.perf_counter()
    H, dt = load_irf(body, coordinates)
    t2 = time.perf_counter()
    ds = body.coordinates(coordinates).irf.H
    record = {"file_size_bytes": path.stat().st_size, "irf_coordinates": coordinates,
              "irf_shape": list(H.shape), "irf_dt_s": dt, "irf_in_memory_bytes": H.nbytes,
              "irf_dataset_storage_bytes": int(ds.id.get_storage_size()),
              "irf_analytic_bytes": H.shape[0] * H.shape[1] * H.shape[2] * BYTES_PER_DOUBLE,
              "open_s": t1 - t0, "read_irf_s": t2 - t1, "read_s": t2 - t0}
    body.close()
    return record


def make_body_file(path: Path, model, spec, settings, reduce_k, irf_sets) -> dict:
    from irf_gen.body_builder import build_body, write_body_file
    from stepper.runtime.progress import Progress

    t0 = time.perf_counter()
    body = build_body(model, spec.reference_conditions, settings, reduce_k=reduce_k, name="paper-beam",
                      irf_sets=irf_sets, progress=Progress(f"IRF {irf_sets[0]}", settings.n_samples - 1, "samples"))
    t1 = time.perf_counter()
    write_body_file(path, body, command=f"benchmarks/irf_size.py (k = {reduce_k}, IRFs for {irf_sets})")
    t2 = time.perf_counter()
    del body
    return {"generation_s": t1 - t0, "write_s": t2 - t1}


def memory_probe(path: str, n_steps: int) -> dict:
    """Child-process part: peak RSS of load_irf + PartitionedHistory, as an ibs run sets up."""
    import numpy as np

    from stepper.io.body_file import load_irf, read_body
    from stepper.solve.history import PartitionedHistory

    baseline, ru_baseline = peak_rss_bytes(), ru_maxrss_bytes()  # interpreter, numpy, scipy, h5py
    body = read_body(path)
    t0 = time.perf_counter()
    H, _ = load_irf(body, "full", n_steps + 1)  # as stepper.solve.methods.flexible_body
    t1 = time.perf_counter()
    after_load, ru_load = peak_rss_bytes(), ru_maxrss_bytes()
    hist = PartitionedHistory(H, n_steps + 1)  # as ConvolutionCoordinates.start
    t2 = time.perf_counter()
    after_history, ru_history = peak_rss_bytes(), ru_maxrss_bytes()
    spectra = sum(s.nbytes for _, _, s in hist.segments)
    body.close()
    return {"baseline_peak_rss_bytes": baseline, "after_load_irf_peak_rss_bytes": after_load,
            "after_partitioned_history_peak_rss_bytes": after_history,
            "load_irf_increase_bytes": after_load - baseline,
            "partitioned_history_increase_bytes": after_history - after_load,
            "ru_maxrss_bytes": {"baseline": ru_baseline, "after_load_irf": ru_load,
                                "after_partitioned_history": ru_history},
            "peak_rss_source": "VmHWM of the child (/proc/self/status); ru_maxrss alongside, which on Linux "
                               "starts from the parent's RSS at spawn",
            "irf_bytes": H.nbytes, "history_spectra_bytes": int(spectra),
            "history_segments": len(hist.segments), "load_irf_s": t1 - t0, "partitioned_history_setup_s": t2 - t1,
            "steps": n_steps, "numpy": np.__version__}


def benchmark(dt, duration, k, folder: Path) -> dict:
    from fibs.presets import PAPER_BEAM, build_fe_model
    from irf_gen.body_builder import IRFSettings

    settings = IRFSettings(dt=dt, duration=duration)
    log(f"irf_size: paper beam FE model (DOLFINx), IRFs dt = {dt:g} s over {duration:g} s "
        f"({settings.n_samples} samples)")
    t0 = time.perf_counter()
    model = build_fe_model(PAPER_BEAM)
    fe_model_s = time.perf_counter() - t0
    files = {}
    for name, reduce_k, irf_sets, coords in (("full", None, ("full", "reduction"), "full"),
                                             ("reduced", k, ("reduction",), "reduction")):
        path = folder / f"paper-beam_{name}.h5"
        log(f"irf_size: {name} body file: generating and writing {path} ...")
        rec = {"reduce_k": reduce_k, "irf_sets": list(irf_sets)}
        reset_peak_rss()
        rec["rss_before_bytes"] = rss_bytes()
        rec.update(make_body_file(path, model, PAPER_BEAM, settings, reduce_k, irf_sets))
        rec["generation_and_write_peak_rss_bytes"] = peak_rss_bytes()
        rec.update(body_file_record(path, coords))
        log(f"irf_size: {name}: {rec['file_size_bytes'] / 1e6:.1f} MB, generation {rec['generation_s']:.1f} s, "
            f"write {rec['write_s']:.1f} s, read {rec['read_s']:.1f} s")
        files[name] = rec
    n = files["full"]["irf_shape"][0]
    analytic = n * n * settings.n_samples * BYTES_PER_DOUBLE
    log("irf_size: peak memory of load_irf + PartitionedHistory in a fresh process ...")
    n_steps = settings.n_samples - 1
    reset_peak_rss()  # so the child does not inherit generation's peak through ru_maxrss
    probe = subprocess.run([sys.executable, __file__, "--memory-probe", str(folder / "paper-beam_full.h5"),
                            "--steps", str(n_steps)], capture_output=True, text=True)
    if probe.returncode:
        raise RuntimeError(f"memory probe failed:\n{probe.stderr}")
    memory = json.loads(probe.stdout)
    log(f"irf_size: peak RSS {memory['after_partitioned_history_peak_rss_bytes'] / 1e9:.2f} GB "
        f"(IRF {memory['irf_bytes'] / 1e9:.2f} GB, history spectra {memory['history_spectra_bytes'] / 1e9:.2f} GB)")
    return {"elements": PAPER_BEAM.elements, "elastic_dofs": n, "dt_s": dt, "duration_s": duration,
            "samples": settings.n_samples, "reduction_k": k,
            "analytic_full_irf_bytes": analytic,
            "analytic_full_irf_formula": f"{n} * {n} * {settings.n_samples} * {BYTES_PER_DOUBLE}",
            "fe_model_s": fe_model_s, "files": files, "memory_full_ibs_setup": memory}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", help="folder for irf_size.json")
    p.add_argument("--quick", action="store_true", help=f"IRFs over {QUICK_DURATION} s only (a check that it works)")
    p.add_argument("--dt", type=float, default=1e-4, help="IRF time step, s")
    p.add_argument("--duration", type=float, help="IRF length, s (default 0.8)")
    p.add_argument("--k", type=int, default=5, help="stations of the reduction")
    p.add_argument("--keep-files", action="store_true", help="keep the body files (in DIR/body-files)")
    p.add_argument("--memory-probe", metavar="BODYFILE", help=argparse.SUPPRESS)
    p.add_argument("--steps", type=int, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.memory_probe:
        print(json.dumps(memory_probe(args.memory_probe, args.steps)))
        return {}
    if not args.out:
        p.error("--out is required")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    duration = args.duration or (QUICK_DURATION if args.quick else 0.8)
    started = time.perf_counter()
    result = {"benchmark": "irf_size", "units": "SI (times in s, sizes in bytes)", "quick": args.quick,
              "machine": machine()}
    if args.keep_files:
        folder = out / "body-files"
        folder.mkdir(exist_ok=True)
        result.update(benchmark(args.dt, duration, args.k, folder))
    else:
        with tempfile.TemporaryDirectory(prefix="fibs-irf-size-", dir=os.environ.get("TMPDIR")) as tmp:
            result.update(benchmark(args.dt, duration, args.k, Path(tmp)))
    result["benchmark_wall_s"] = time.perf_counter() - started
    result["load_average_at_end"] = list(os.getloadavg())
    write_json(out / "irf_size.json", result)
    return result


if __name__ == "__main__":
    main()
