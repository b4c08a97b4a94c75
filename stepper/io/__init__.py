"""Files: body files (HDF5), results, XDMF. Plain Python and numpy: reading a file loads no compiler."""
