#!/usr/bin/env python3
"""The fuzz suite of tests/test_fuzz.py, run longer (random seeds, SCALE x the examples).

    benchmarks/fuzz.py [--scale 20] [--out out/benchmarks/fuzz.json]

Counts every outcome (refused, ran, unchanged, ...) per suite; any traceback, silently
accepted invalid input or file left behind fails the run (exit 1) with hypothesis's
falsifying example. Needs DOLFINx once (the small body file the body-file cases mutate).
"""
import argparse
import os
import sys
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))


class _Capture:
    """capsys for the command-line cases outside pytest: stderr into a buffer."""

    def readouterr(self):
        text = sys.stderr.getvalue()
        sys.stderr.seek(0)
        sys.stderr.truncate()
        return type("Captured", (), {"out": "", "err": text})()


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scale", type=float, default=20.0, help="multiple of the test suite's example counts")
    p.add_argument("--out", default=str(ROOT / "out" / "benchmarks" / "fuzz.json"))
    args = p.parse_args(argv)
    os.environ["FIBS_FUZZ_SCALE"] = str(args.scale)
    import io
    import tempfile

    from hypothesis.configuration import set_hypothesis_home_dir

    set_hypothesis_home_dir(os.path.join(tempfile.gettempdir(), "floating-ibs-hypothesis"))  # not the source tree

    import fuzzing
    import test_fuzz
    from _common import log, machine, write_json

    fuzzing.small_body_file()
    timings, failed = {}, None
    for name in ("test_fuzzed_scenes", "test_fuzzed_flexible_scenes", "test_fuzzed_command_lines",
                 "test_fuzzed_body_file_bytes", "test_fuzzed_body_file_structure",
                 # issue 26's classes
                 "test_fuzzed_pulses_against_the_time_step", "test_fuzzed_points_against_the_section",
                 "test_fuzzed_dependent_initial_velocities", "test_fuzzed_gravity_and_its_effect",
                 "test_fuzzed_body_attributes_against_the_data"):
        test = getattr(test_fuzz, name)
        started = time.perf_counter()
        real_stderr, sys.stderr = sys.stderr, io.StringIO()
        try:
            test(_Capture()) if name == "test_fuzzed_command_lines" else test()
        except Exception as exc:  # hypothesis re-raises the shrunk failure(s), with the mutation as a note
            failed = f"{name}: " + "".join(traceback.format_exception(exc))[-20000:]
        finally:
            sys.stderr = real_stderr
        timings[name] = round(time.perf_counter() - started, 2)
        log(f"{name}: {timings[name]} s")
        if failed:
            break
    outcomes = {f"{suite}: {outcome}": n for (suite, outcome), n in sorted(fuzzing.OUTCOMES.items())}
    total = sum(outcomes.values())
    write_json(Path(args.out), {"scale": args.scale, "examples": total, "outcomes": outcomes, "seconds": timings,
                                "failure": failed, "machine": machine()})
    for key, n in outcomes.items():
        log(f"  {key}: {n}")
    log(f"{total} examples, {'FAILED: ' + failed if failed else '0 failures'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
