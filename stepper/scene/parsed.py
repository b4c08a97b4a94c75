"""A scene as parsed and checked: what load_scene gives and build turns into a Problem, one
record for planar and spatial scenes (stepper.scene.parse, stepper.scene.spatial_parse)."""
from dataclasses import dataclass, field
from pathlib import Path

from stepper.solve.integrator import NewtonSettings
from stepper.solve.newmark import Newmark


@dataclass
class Scene:
    path: Path
    name: str
    effects: frozenset
    gravity: tuple
    solver: dict
    bodies: list
    joints: list
    loads: list
    sensors: list
    output: dict
    independent: tuple
    body_files: dict = field(default_factory=dict)  # body name -> Body (flexible)
    couplings: dict = field(default_factory=dict)  # body name -> its checked Coupling (stepper.solve.coupling)
    given: list = field(default_factory=list)  # per body, the initial-state keys its table gives
    memory: int = 0  # bytes the run will hold (stepper.runtime.resources), summed as bodies are opened

    @property
    def newmark(self) -> Newmark:
        return Newmark(self.solver["dt"], self.solver["beta"], self.solver["gamma"])

    @property
    def newton(self) -> NewtonSettings:
        return NewtonSettings(self.solver["newton_tolerance"], self.solver["newton_max_iterations"],
                              relative=self.solver["newton_relative"])
