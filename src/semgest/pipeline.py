"""Deprecated: the synthesis moved to :mod:`semgest.synth` (options, models, run, outputs)
and the terminal text to :mod:`semgest.commands.synth`. This module re-exports the names it
had, for code outside this package; nothing inside it imports this module."""

import warnings

from semgest.commands.synth import demo_command, summary, synth_command
from semgest.motion.smoothing import smooth_and_untwist
from semgest.synth.clock import in_background
from semgest.synth.decode import merge_and_decode
from semgest.synth.models import PACKAGE_MODELS, SAMPLE_SPEECH, Models, load_models, warm_up
from semgest.synth.options import SynthOptions
from semgest.synth.outputs import captions, write_outputs
from semgest.synth.run import TIMELINE_FORMAT, SynthResult, synthesize

__all__ = ["PACKAGE_MODELS", "SAMPLE_SPEECH", "TIMELINE_FORMAT", "Models", "SynthOptions",
           "SynthResult", "captions", "demo_command", "in_background", "load_models",
           "merge_and_decode", "smooth_and_untwist", "summary", "synth_command", "synthesize",
           "warm_up", "write_outputs"]

warnings.warn("semgest.pipeline is deprecated: import from semgest.synth (or use "
              "semgest.Synthesizer)", DeprecationWarning, stacklevel=2)
