"""``semgest.pipeline``, kept for code outside the package: it warns and re-exports."""

import importlib
import sys

import pytest


def test_pipeline_warns_and_reexports_the_synth_names():
    sys.modules.pop("semgest.pipeline", None)
    with pytest.warns(DeprecationWarning, match="semgest.synth"):
        pipeline = importlib.import_module("semgest.pipeline")
    from semgest.synth import SynthOptions, load_models, synthesize, write_outputs

    assert pipeline.SynthOptions is SynthOptions
    assert pipeline.load_models is load_models
    assert pipeline.synthesize is synthesize
    assert pipeline.write_outputs is write_outputs
