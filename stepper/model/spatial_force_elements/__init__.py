"""Springs, dampers and stops between bodies in space (issue 24 item 3) over the joints'
markers (stepper.model.spatial_joints.markers): one module per kind (registry.py), the table the
step loop reads (elements.py, table.py) and its compiled loads, Newton terms, energies
(coordinates.py, terms.py)."""
