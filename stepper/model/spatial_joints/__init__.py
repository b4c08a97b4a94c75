"""Joints between bodies that turn in space (issue 23 item 5): markers (markers.py), basic
constraints as compiled kernels (basic.py), one module per joint kind (registry.py), and a
joint's rows in the tables the step loop reads (joint.py, table.py)."""
