"""Where the commands get their body files: a given file, a cached preset, or one a scene
asks for (generated on first use, then cached). Shared by ``fibs run`` and ``fibs compare``."""
import sys

from stepper.io.body_file import read_body
from stepper.solve.history import AUTO


def _log(message):
    print(message, file=sys.stderr)


def example_body(body_name, method, k, dt, duration, body_file=None, history=AUTO, **overrides):
    """The body file a method needs: the given one, or the cached preset (made on first use,
    ``overrides`` replacing its BeamSpec fields); the recursive history needs no full IRFs, and
    ffr-reduced no IRFs at all."""
    from fibs.presets import cached_body
    from stepper.solve.coupling import IRF, coordinate_set_of, plan

    if body_file:
        return read_body(body_file)
    reduced = coordinate_set_of(method) == "reduction"
    full_irf = method == "ibs" and plan(method, history).kernel == IRF
    return cached_body(body_name, dt, duration, k if reduced else None, full_irf,
                       log=_log, reduced_irf=not reduced or method == "ibs-reduced", **overrides)


def scene_generator(spec, dt, duration, reduce_k, full_irf, damping, measured=None):
    from fibs.presets import generated_body

    return generated_body(spec, dt, duration, reduce_k, full_irf, damping, measured, log=_log)
