"""What every layer runs on: compiled kernels, dense kernels, BLAS threads, limits, progress, resources."""
