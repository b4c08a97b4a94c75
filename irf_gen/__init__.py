"""Offline IRF generation: FE assembly of the constrained auxiliary structure, its
floating-frame inertia data, the Lagrange-interpolation reduction, IRFs, body files."""
