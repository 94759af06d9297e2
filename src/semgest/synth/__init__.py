"""Synthesis end to end: :mod:`~semgest.synth.options` (what to do),
:mod:`~semgest.synth.models` (loading, checks, the retriever and its fallback),
:mod:`~semgest.synth.run` (the stages, returning a :class:`SynthResult`),
:mod:`~semgest.synth.decode` (merge and decode), :mod:`~semgest.synth.outputs` (the result
folder, written atomically). Terminal text is made by :mod:`semgest.commands`."""

from semgest.motion.smoothing import smooth_and_untwist
from semgest.synth.decode import merge_and_decode
from semgest.synth.models import PACKAGE_MODELS, SAMPLE_SPEECH, Models, load_models, warm_up
from semgest.synth.options import SynthOptions
from semgest.synth.outputs import captions, write_outputs
from semgest.synth.run import SynthResult, synthesize

__all__ = ["PACKAGE_MODELS", "SAMPLE_SPEECH", "Models", "SynthOptions", "SynthResult",
           "captions", "load_models", "merge_and_decode", "smooth_and_untwist", "synthesize",
           "warm_up", "write_outputs"]
