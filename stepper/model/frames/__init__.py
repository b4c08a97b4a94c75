"""Floating frames of reference: the kinematics and inertia terms of a body's frame."""
