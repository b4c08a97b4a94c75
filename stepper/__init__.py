"""Floating-IBS stepper: reads body files (numpy, scipy, h5py only; never DOLFINx)."""
