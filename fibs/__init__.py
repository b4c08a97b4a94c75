"""The ``fibs`` command line: presets of the paper's examples, runs, comparisons, the demo."""
