#!/usr/bin/env python3
"""Run the benchmarks and write a summary (`make benchmarks`).

    benchmarks/run_all.py --out DIR [--quick] [--skip NAME ...]

history_convolution  direct vs partitioned-FFT history sum (Eq. 18), time against steps N
irf_size             body file size, generation/write/read times, memory of a full-IRF setup
demo_timing          `fibs demo` cold (fresh cache) and warm; skipped with --quick
effects              time saved by leaving physical effects out (paper beam scene)
reduction_table      reduced against full frequencies for k = 3..16

Each writes NAME.json (and history_convolution.png) into DIR; this writes DIR/summary.md.
"""
import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import demo_timing  # noqa: E402
import effects  # noqa: E402
import history_convolution  # noqa: E402
import reduction_table  # noqa: E402
import irf_size  # noqa: E402
from _common import log, machine  # noqa: E402

BENCHMARKS = {"history_convolution": history_convolution, "irf_size": irf_size, "demo_timing": demo_timing,
              "effects": effects, "reduction_table": reduction_table}


def _mb(n_bytes):
    return f"{n_bytes / 1e6:,.1f} MB"


def history_section(r: dict) -> list[str]:
    s = r["settings"]
    lines = ["## History sum (paper Eq. 18): direct vs partitioned FFT", "",
             f"One run = building the history object and N x (push, history), as the integrator does; "
             f"random n x n kernels; partitioned block {s['block']}. Direct runs estimated over "
             f"{s['direct_budget_s']:g} s are not run: their time is the last measured one scaled by "
             "(N / N_measured)^2 (marked *est*), and the partitioned result is checked against the literal "
             "sum at sampled steps instead.", "",
             "Wall time, with the process's CPU time in parentheses (both methods run on one core, so CPU "
             "time is the better number on a busy machine).", "",
             "| n | N | direct (s) | partitioned (s) | speed-up (wall) | max rel. difference |",
             "|---:|---:|---:|---:|---:|---:|"]
    for run in r["runs"]:
        d, f = run["direct"], run["partitioned"]
        direct = f"{d['wall_s']:.3g} *est*" if d["estimated"] else f"{d['wall_s']:.3g} ({d['cpu_s']:.3g})"
        lines.append(f"| {run['n']} | {run['steps']} | {direct} | {f['wall_s']:.3g} ({f['cpu_s']:.3g}) | "
                     f"{run['speedup']:.3g} | {run['max_relative_difference']:.1e} |")
    lines += ["", "Scaling exponent p of time ~ N^p (least squares on log-log; direct on measured runs only):", "",
              "| n | direct | partitioned |", "|---:|---:|---:|"]
    fmt = lambda v: "n/a" if v is None else f"{v:.2f}"  # noqa: E731
    for n, e in r["scaling_exponent"].items():
        lines.append(f"| {n} | {fmt(e['direct'])} (N = {', '.join(map(str, e['direct_fitted_on_steps']))}) | "
                     f"{fmt(e['partitioned'])} |")
    lines += ["", "![history sum timing](history_convolution.png)", ""]
    return lines


def size_section(r: dict) -> list[str]:
    m = r["memory_full_ibs_setup"]
    lines = ["## Body files of the paper beam", "",
             f"{r['elements']} elements, {r['elastic_dofs']} elastic dofs, IRFs at dt = {r['dt_s']:g} s over "
             f"{r['duration_s']:g} s ({r['samples']} samples); FE model built in {r['fe_model_s']:.2f} s. "
             f"Analytic size of the full IRF: {r['analytic_full_irf_formula']} bytes = "
             f"{r['analytic_full_irf_bytes']:,} bytes ({_mb(r['analytic_full_irf_bytes'])}).", "",
             "| file | IRF shape | file size | generation (s) | write (s) | read (s) | peak RSS generating "
             "(RSS before) |",
             "|---|---|---:|---:|---:|---:|---:|"]
    for name, f in r["files"].items():
        what = "full IRFs" if name == "full" else f"k = {f['reduce_k']} reduced IRFs"
        lines.append(f"| {what} | {' x '.join(map(str, f['irf_shape']))} | {f['file_size_bytes']:,} bytes "
                     f"({_mb(f['file_size_bytes'])}) | {f['generation_s']:.2f} | {f['write_s']:.2f} | "
                     f"{f['read_s']:.2f} | {_mb(f['generation_and_write_peak_rss_bytes'])} ({_mb(f['rss_before_bytes'])}) |")
    lines += ["", "Reads are from the page cache (the file was just written).", "",
              f"Full-IRF ibs setup in a fresh process (load_irf + PartitionedHistory for {m['steps']} steps): "
              f"peak RSS {_mb(m['after_partitioned_history_peak_rss_bytes'])} "
              f"(baseline {_mb(m['baseline_peak_rss_bytes'])}, +{_mb(m['load_irf_increase_bytes'])} loading the "
              f"IRF in {m['load_irf_s']:.2f} s, +{_mb(m['partitioned_history_increase_bytes'])} building the "
              f"history in {m['partitioned_history_setup_s']:.2f} s; its kernel spectra hold "
              f"{_mb(m['history_spectra_bytes'])} in {m['history_segments']} segments).", ""]
    return lines


def demo_section(r: dict) -> list[str]:
    c, w = r["cold"], r["warm"]
    ok = lambda x: "" if x["returncode"] == 0 else f" (FAILED, exit status {x['returncode']}, see {x['log']})"  # noqa: E731
    return ["## `fibs demo`", "",
            f"- cold (fresh FIBS_CACHE, includes body file generation): {c['wall_s']:.1f} s{ok(c)}; "
            f"target under {r['target_cold_s']:.0f} s: {'met' if r['cold_meets_target'] else 'NOT met'}",
            f"- warm (cached body files): {w['wall_s']:.1f} s{ok(w)}",
            f"- cache after the cold run: {_mb(c['cache_bytes_after'])}"] + [
            f"- cold, {example}: " + ", ".join(f"{m} {t:.1f} s" for m, t in times.items())
            for example, times in c.get("method_wall_s", {}).items()] + [""]




def effects_section(r: dict) -> list[str]:
    lines = [f"## Effects ({r['scene']}, {r['method']}, {r['duration_s']:g} s)", "",
             "| effects | wall (s) | Newton iterations/step |", "|---|---:|---:|"]
    lines += [f"| {label} | {v['wall_s']:.2f} | {v['newton_iterations_per_step']:.2f} |" for label, v in r["runs"].items()]
    return lines + [""]


def reduction_section(r: dict) -> list[str]:
    lines = ["## Lagrange reduction: lowest frequencies (Hz)", ""]
    for body, rows in r["bodies"].items():
        lines += [f"{body}:", "", "| k | f1 | f2 | f3 |", "|---|---:|---:|---:|"]
        lines += [f"| {k} | " + " | ".join(f"{f:.5g}" for f in v[:3]) + " |" for k, v in rows.items()]
        lines.append("")
    return lines


SECTIONS = {"history_convolution": history_section, "irf_size": size_section, "demo_timing": demo_section,
            "effects": effects_section, "reduction_table": reduction_section}


def summary(results: dict, skipped: list[str], quick: bool) -> str:
    m = machine()
    lines = ["# Benchmarks" + (" (quick mode: small sizes, a check that the scripts work)" if quick else ""), "",
             f"{m['date']}, code {m['code_revision']}; {m['processor']}, {m['cpu_count']} CPUs, Python {m['python']}, "
             f"numpy {m['numpy']}, BLAS {m['blas']}. SI units; JSON files alongside.", ""]
    for name, result in results.items():
        lines += SECTIONS[name](result)
        load = [result["machine"]["load_average"][0], result["load_average_at_end"][0]]
        busy = max(load) > 1.5 * (m["cpu_count"] or 1)
        lines += [f"Load average (1 min) at start and end: {load[0]:.1f}, {load[1]:.1f}"
                  + (f" on {m['cpu_count']} CPUs: the machine was busy, these timings are inflated." if busy else "."),
                  ""]
    for name in skipped:
        lines += [f"## {name}", "", f"Not run{' (quick mode)' if quick and name == 'demo_timing' else ''}.", ""]
    return "\n".join(lines)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="folder for the JSON files, figure and summary.md")
    p.add_argument("--quick", action="store_true", help="small sizes; skips demo_timing")
    p.add_argument("--skip", action="append", default=[], choices=list(BENCHMARKS), help="leave one out")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    skipped = set(args.skip) | ({"demo_timing"} if args.quick else set())
    results = {}
    for name, module in BENCHMARKS.items():
        if name in skipped:
            continue
        t0 = time.perf_counter()
        log(f"== {name}")
        results[name] = module.main(["--out", str(out)] + (["--quick"] if args.quick and name != "demo_timing" else []))
        log(f"== {name}: {time.perf_counter() - t0:.1f} s")
    path = out / "summary.md"
    path.write_text(summary(results, [n for n in BENCHMARKS if n in skipped], args.quick) + "\n")
    log(f"wrote {path}")


if __name__ == "__main__":
    main()
