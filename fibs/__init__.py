"""The ``fibs`` command line: presets of the paper's examples, runs, comparisons, the demo."""
import os

# The stepper solves many small dense systems; OpenBLAS threads cost more than they give
# there (measured 4x slower). Set before numpy loads; a user's own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
