"""Gmsh geometry builders. Each writes a ``.msh`` file with named physical groups (SI units, m)."""
