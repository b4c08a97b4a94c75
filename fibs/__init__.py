"""The ``fibs`` command line: presets of the paper's examples, runs, comparisons, the demo."""
import os

# The stepper solves many small dense systems; OpenBLAS threads cost more than they give
# there (measured 4x slower). Set before numpy loads; a user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# The fibs process runs numba code on one thread only, so array reference counts need no
# atomic instructions (stepper/compiled.py; measured 11-26 % of a run's time). Set before the
# stepper loads; FIBS_PLAIN_REFCOUNTS=0 keeps numba's atomic counts (needed by a process that
# also runs numba code in threads).
os.environ.setdefault("FIBS_PLAIN_REFCOUNTS", "1")
