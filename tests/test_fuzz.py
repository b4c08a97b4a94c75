"""Property-based fuzzing of every input: scenes, command-line arguments, body files (types,
signs, ranges, sizes, shapes, bytes). 0 tracebacks, 0 silently accepted invalid inputs,
0 files left after a failure. The oracles are in tests/fuzzing.py; FIBS_FUZZ_SCALE
multiplies the example counts (benchmarks/fuzz.py runs them longer)."""
import os

import pytest
from hypothesis import HealthCheck, given, settings

import fuzzing

pytestmark = pytest.mark.dolfinx  # the body-file cases generate one small body file
SCALE = float(os.environ.get("FIBS_FUZZ_SCALE", "1"))


def fuzz_settings(n):
    return settings(max_examples=int(n * SCALE), deadline=None, derandomize=SCALE == 1, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.function_scoped_fixture])


def test_the_base_scene_runs():
    """The control case: the unmutated scene is accepted and runs (so a refusal is the mutation's)."""
    assert fuzzing.check_scene(fuzzing.BASE_SCENE, steps=10) == "ran"


@fuzz_settings(1000)
@given(fuzzing.scene_mutations())
def test_fuzzed_scenes(raw):
    fuzzing.check_scene(raw)


def test_the_flexible_base_scene_runs():
    assert fuzzing.check_scene(fuzzing.flexible_scene(), steps=10) == "ran"


@fuzz_settings(300)
@given(fuzzing.scene_mutations(base=fuzzing.flexible_scene))
def test_fuzzed_flexible_scenes(raw):
    fuzzing.check_scene(raw)


@fuzz_settings(300)
@given(fuzzing.cli_mutations())
def test_fuzzed_command_lines(capsys, case):
    bad, argv = case
    fuzzing.check_cli(bad, argv, lambda: capsys.readouterr().err)


@fuzz_settings(300)
@given(fuzzing.byte_mutations())
def test_fuzzed_body_file_bytes(edits):
    fuzzing.check_bytes(edits)


@fuzz_settings(400)
@given(fuzzing.structure_mutations())
def test_fuzzed_body_file_structure(mutation):
    fuzzing.check_structure(mutation)


# issue 26's classes: each input refused, said or quiet as its own oracle decides
@fuzz_settings(150)
@given(fuzzing.pulse_mutations())
def test_fuzzed_pulses_against_the_time_step(case):
    fuzzing.check_pulse(case)


@fuzz_settings(100)
@given(fuzzing.point_mutations())
def test_fuzzed_points_against_the_section(case):
    fuzzing.check_point(case)


@fuzz_settings(100)
@given(fuzzing.velocity_mutations())
def test_fuzzed_dependent_initial_velocities(case):
    fuzzing.check_velocity(case)


@fuzz_settings(100)
@given(fuzzing.gravity_mutations())
def test_fuzzed_gravity_and_its_effect(raw):
    fuzzing.check_gravity(raw)


@fuzz_settings(100)
@given(fuzzing.attribute_mutations())
def test_fuzzed_body_attributes_against_the_data(mutation):
    fuzzing.check_attribute(mutation)
