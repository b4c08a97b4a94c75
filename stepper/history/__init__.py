"""The history sum of the Duhamel convolution (paper Eq. 18), exact and fast.

With mu_i = (lambda_i + lambda_{i+1}) dt / 2 the elastic coordinates are
  q_{n+1} = sum_{i=0}^{n} H_{n+1-i} mu_i = history_{n+1} + H_1 mu_n,
  history_{n+1} = sum_{i=0}^{n-1} H_{n+1-i} mu_i   (lags >= 2: only known inputs).
Summed directly this is O(N^2) in the number of steps. ``PartitionedHistory`` evaluates the
same sum with a uniformly-doubling partition of the kernel (Gardner 1995): lags
[2, 2+B) directly each step, and lag segments of length L = B, 2B, 4B, ... by FFT once
every L steps, when an input block of that length completes. Exact to round-off, and
O(N log N) work. ``RecursiveHistory`` evaluates it from a state-space realization of the
IRF (stepper.realization): O(order x inputs) per step, O(modes x (inputs + outputs)) for one
in decoupled modes, no IRF in memory, runs of any length.

``auto``, the default of scenes and presets, is stepper.methods.history_for's choice: the
IRFs' exact realization where they are computed by Newmark's rule (checked against the stored
IRF), the stored IRF's partitioned sum where they are not (measured, modal).

Each history is one module here, made as ``HISTORIES[name](kernel, capacity)`` (an IRF
H[n_out, n_in, n_t], or a Realization for ``recursive``), and offers ``push(mu)`` and
``history()``. The step loop (stepper.step_kernel) evaluates the same compiled sums,
``near_history`` and the realization's recursion, over the histories' arrays, and returns to
Python for ``far_update`` only.
"""
import numpy as np

from stepper.history.direct import DirectHistory
from stepper.history.partitioned import PartitionedHistory
from stepper.history.recursive import RecursiveHistory
from stepper.realization import Realization

HISTORIES = {"partitioned": PartitionedHistory, "direct": DirectHistory, "recursive": RecursiveHistory}
AUTO = "auto"
HISTORY_CHOICES = (AUTO, *HISTORIES)


def first_sample(kernel) -> np.ndarray:
    """H_1 of an IRF or a realization (C B)."""
    return kernel.C @ kernel.B if isinstance(kernel, Realization) else kernel[:, :, 1]


def samples_held(kernel) -> float:
    """How many samples a kernel can give: a stored IRF's length, a realization's all."""
    return np.inf if isinstance(kernel, Realization) else kernel.shape[2]
