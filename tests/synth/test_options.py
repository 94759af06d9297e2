"""Synthesis options read back from a timeline: former names, unknown keys."""

from semgest.synth.options import SynthOptions, renamed_fields


def test_saved_options_round_trip_and_read_the_former_density_name():
    options = SynthOptions(seed=3, density=0.5, semantic=False)
    assert SynthOptions.from_json(options.as_json()) == options
    old = {**SynthOptions().as_json(), "density_bias": 1.5, "no_such_option": 1}
    del old["density"]
    assert SynthOptions.from_json(old).density == 1.5
    assert renamed_fields({"density_bias": 2.0, "seed": 1}) == {"density": 2.0, "seed": 1}
