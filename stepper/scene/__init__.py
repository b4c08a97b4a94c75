"""The scene language: TOML schema, checks, preflight, and the parse that builds a Problem."""
