"""Joints between bodies that turn in space (issue 23 item 5): markers (markers.py), basic
constraints as compiled kernels (basic.py: rows, Jacobian, nu, gamma), one module per joint kind
(registry.py), a joint's rows in the tables the step loop reads (joint.py, table.py, with the
t = 0 assembly check), the constraint forces and their geometric stiffness (forces.py, on the
scalar-load core of scalar_loads.py, shared with stepper.model.spatial_force_elements), the
joints' loads per marker (reactions.py) and the lock check (mobility.py)."""
