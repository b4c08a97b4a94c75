"""The history sum of the Duhamel convolution (paper Eq. 18), exact and fast.

With mu_i = (lambda_i + lambda_{i+1}) dt / 2 the elastic coordinates are
  q_{n+1} = sum_{i=0}^{n} H_{n+1-i} mu_i = history_{n+1} + H_1 mu_n,
  history_{n+1} = sum_{i=0}^{n-1} H_{n+1-i} mu_i   (lags >= 2: only known inputs).
Summed directly this is O(N^2) in the number of steps. ``PartitionedHistory`` evaluates the
same sum with a uniformly-doubling partition of the kernel (Gardner 1995): lags
[2, 2+B) directly each step, and lag segments of length L = B, 2B, 4B, ... by FFT once
every L steps, when an input block of that length completes. Exact to round-off, and
O(N log N) work. ``RecursiveHistory`` evaluates it from a state-space realization of the
IRF (stepper.solve.realization): O(order x inputs) per step, O(modes x (inputs + outputs)) for one
in decoupled modes, no IRF in memory, runs of any length.

``auto``, the default of scenes and presets, is stepper.solve.coupling.plan's choice: the
IRFs' exact realization where they are computed by Newmark's rule (checked against the stored
IRF), the stored IRF's partitioned sum where they are not (measured, modal).

Each history is one module here, made as ``HISTORIES[name](kernel, capacity)`` (an IRF
H[n_out, n_in, n_t], or a Realization for ``recursive``), and offers ``push(mu)`` and
``history()``. The step loop (stepper.solve.step_kernel) evaluates the same compiled sums,
``near_history`` and the realization's recursion, over the histories' arrays, and returns to
Python for ``far_update`` only.
"""
import importlib

AUTO = "auto"
# one module per history, stepper.solve.history.<name>, holding its class; imported when first asked
# for (HISTORIES, or the class by name): their compiled sums load numba, which the commands that
# only name the histories (`fibs --help`, the scene checks of `fibs info`'s neighbours) never need;
# with what it sums (stepper.solve.coupling): the stored IRF read as it goes, the IRF read into
# memory first, or a realization
IRF, IRF_IN_MEMORY, REALIZATION = "irf", "irf in memory", "realization"
_CLASSES = {"partitioned": ("PartitionedHistory", IRF), "direct": ("DirectHistory", IRF_IN_MEMORY),
            "recursive": ("RecursiveHistory", REALIZATION)}
KERNELS = {key: sums for key, (_, sums) in _CLASSES.items()}
HISTORY_CHOICES = (AUTO, *_CLASSES)


def __getattr__(name):
    if name == "HISTORIES":
        return {key: __getattr__(cls) for key, (cls, _) in _CLASSES.items()}
    module = next((key for key, (cls, _) in _CLASSES.items() if cls == name), None)
    if module is None:
        raise AttributeError(f"module 'stepper.solve.history' has no attribute {name!r}")
    return getattr(importlib.import_module(f"stepper.solve.history.{module}"), name)


def first_sample(kernel):
    """H_1 of an IRF or a realization (C B)."""
    from stepper.solve.realization import Realization

    return kernel.C @ kernel.B if isinstance(kernel, Realization) else kernel[:, :, 1]


def samples_held(kernel) -> float:
    """How many samples a kernel can give: a stored IRF's length, a realization's all."""
    from stepper.solve.realization import Realization

    return float("inf") if isinstance(kernel, Realization) else kernel.shape[2]
