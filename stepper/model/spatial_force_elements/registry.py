"""The spatial force element kinds, one line each (their classes give coordinate, law and
constants; stepper.model.spatial_force_elements.elements)."""
from stepper.model.spatial_force_elements.rotational import RotationalSpringDamper
from stepper.model.spatial_force_elements.stop import Stop
from stepper.model.spatial_force_elements.translational import TranslationalSpringDamper

KINDS = {
    "translational": TranslationalSpringDamper,
    "rotational": RotationalSpringDamper,
    "stop": Stop,
}
