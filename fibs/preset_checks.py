"""Checks of a preset run's options (``fibs run paper-beam ...``) before any body file is
generated or read: methods the example supports, a duration of at least one step, Newmark
parameters, stations the model can hold, and the memory the run will need."""
from fibs.presets import BODIES
from stepper.solve.history import AUTO
from stepper.solve.coupling import IRF, coordinate_set_of, plan
from stepper.runtime.limits import (BEAM_DOFS_PER_NODE, STATIC_MODES_MAX, parameter_problem, reduced_coordinates,
                            size_problem, static_modes_max)
from stepper.runtime.resources import irf_generation_bytes, irf_history_bytes, recorder_bytes, too_big

PRESET_ENTITIES = 4  # bodies, sensors and joints of the presets, at most (the slider-crank)


def _refuse(option, problem, fix):
    raise ValueError(f"argument {option}: {problem}. Fix: {fix}")


def check_preset(name, spec, method, dt, duration, k, beta=0.25, gamma=0.5, body_file=None, basis="lagrange",
                 static_correction=False, history=AUTO):
    allowed = spec.methods + ("ffr-reduced",)
    if method not in allowed:
        _refuse("--method", f"{method!r} is not available for {name}", f"use one of: {', '.join(allowed)}")
    if duration < dt:
        _refuse("--duration", f"{duration:g} s is shorter than one step (dt = {dt:g} s)", "give duration >= dt")
    bad = parameter_problem(dt, beta, gamma, method)
    if bad:
        _refuse(f"--{bad[0]}", bad[1], bad[2].replace("beta = ", "--beta ").replace("gamma = ", "--gamma "))
    beam = BODIES[spec.body]
    reduced = coordinate_set_of(method) == "reduction"
    bad = size_problem(basis, k, beam.elements + 1) if body_file is None else None  # also when unused: no silent k
    if bad:
        _refuse("--basis" if bad[0] == "basis" else "--nodes", bad[1], bad[2])
    steps = int(round(duration / dt))
    # elastic coordinates (3 dofs per node, 3 held)
    n = reduced_coordinates(basis, k, STATIC_MODES_MAX * static_correction) if reduced else 3 * beam.elements
    needed = recorder_bytes(steps, PRESET_ENTITIES, PRESET_ENTITIES, PRESET_ENTITIES)
    if method.startswith("ibs"):  # IRFs made for the reduction always, for the full set where convolved
        convolved = plan(method, history).kernel == IRF
        needed += max(irf_history_bytes(n, n, steps) if convolved else 0,
                      irf_generation_bytes(n, steps + 1) if convolved or reduced else 0)
    problem = too_big(needed)
    if problem:
        _refuse("--duration", f"{steps} steps of {name} {method} {problem}",
                "shorten --duration, lengthen --dt, or use ibs-reduced with fewer --nodes")


def check_irf_options(args, spec):
    """``fibs irf`` options that would fail only after the IRFs were computed, checked first."""
    if args.duration < args.dt:
        _refuse("--duration", f"{args.duration:g} s is shorter than one step (dt = {args.dt:g} s)", "give duration >= dt")
    if args.static_correction and args.basis != "modal":
        _refuse("--static-correction", f"applies to --basis modal, not {args.basis}", "add --basis modal or leave it out")
    needs_reduction = args.no_full_irf or (args.measured and args.measured_on == "reduction")
    if needs_reduction and not args.reduce:
        _refuse("--reduce", "is missing, but --no-full-irf or --measured-on reduction needs the reduction",
                "give --reduce K")
    model = "solid" if spec is None else args.model or "beam"  # a mesh is a solid
    if args.spatial and model == "beam":
        _refuse("--spatial", "applies to solids (a mesh, or --model solid); the planar beam moves in its plane only",
                "leave it out, or use the spatial beam (--model beam3d), which always has spatial data")
    if spec is None or model == "solid":  # a mesh or a solid: checked as they are built
        return
    elements = args.elements or spec.elements
    bad = size_problem(args.basis, args.reduce, elements + 1, model) if args.reduce else None
    if bad:
        _refuse("--reduce", bad[1], bad[2])
    samples = int(round(args.duration / args.dt)) + 1
    n = BEAM_DOFS_PER_NODE[model] * elements  # 3 (6) dofs per node, as many held by the reference conditions
    needed = irf_generation_bytes(n, 0 if args.no_full_irf else samples)
    if args.reduce:
        needed += irf_generation_bytes(reduced_coordinates(args.basis, args.reduce, static_modes_max(model)
                                                           * args.static_correction, model), samples)
    problem = too_big(needed)
    if problem:
        _refuse("--duration", f"IRFs of {n} coordinates over {samples} samples: {problem}",
                "shorten --duration, lengthen --dt, use fewer --elements or --no-full-irf with --reduce K")


def check_compare(example, dt, duration, k, sweep):
    """``fibs compare``'s options for every run it will make, before the first one."""
    from fibs.compare import compare_runs, solver_overrides
    if example.endswith(".toml"):
        from stepper.scene.parse import load_scene

        for _, method, kk, history in compare_runs(("ffr", "ibs", "ibs-reduced"), k, sweep):
            load_scene(example, None, solver_overrides(method, dt, duration, kk, history), open_bodies=False)
        return
    from fibs.examples import EXAMPLES

    if example not in EXAMPLES:
        raise ValueError(f"unknown example {example!r}: give one of {', '.join(EXAMPLES)} or a scene file (.toml)")
    spec = EXAMPLES[example]
    dt = spec.dt if dt is None else dt
    duration = spec.duration if duration is None else duration
    for _, method, kk, history in compare_runs(spec.methods, k, sweep):
        check_preset(example, spec, method, dt, duration, k if kk is None else kk, history=history)
