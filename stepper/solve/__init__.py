"""Time stepping: Newmark, bordered Newton, the compiled step loop, histories, realizations, methods."""
