"""The Python API: load the models once, synthesise many speeches.

::

    from semgest import Synthesizer

    synth = Synthesizer.load()                      # the packaged demo models
    result = synth.synthesize("talk.wav", text="Great idea, I have three reasons.")
    for g in result.gestures:
        print(g.id, g.label, g.trigger_word, g.merge_time)
    result.save("out/")                             # the folder `semgest synth` writes
    result.to_bvh("talk.bvh"); result.to_glb("talk.glb")
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from semgest.audio.transcript import Words
from semgest.errors import SemgestError
from semgest.library import load_library
from semgest.motion.bvh import save_bvh
from semgest.motion.gltf import save_glb
from semgest.motion.motion import Motion
from semgest.synth.models import Models, load_models, warm_up
from semgest.synth.options import SynthOptions, renamed_fields
from semgest.synth.outputs import write_outputs
from semgest.synth.run import SynthResult, synthesize

__all__ = ["Gesture", "Result", "SynthOptions", "Synthesizer"]


@dataclass(frozen=True)
class Gesture:
    """A semantic gesture placed in the motion; times in seconds from the speech's start."""

    id: str  # the library gesture's id, e.g. "thumbs_up"
    label: str  # its label, e.g. "THUMBS UP"
    trigger_word: str
    word_index: int  # index into :attr:`Result.words`
    merge_time: float  # the beat its stroke is merged at
    start: float  # the stroke's first and last moment in the motion
    end: float
    hands: str  # "left", "right" or "both"


class Result:
    """One synthesis: the motion, the words with times, the placed gestures."""

    def __init__(self, synth: SynthResult):
        self._synth = synth

    @property
    def motion(self) -> Motion:
        """The animation on the default skeleton (cm, Y up, facing +Z)."""
        return self._synth.motion

    @property
    def words(self) -> Words:
        return self._synth.words

    @property
    def gestures(self) -> list[Gesture]:
        return [Gesture(g.gesture_id, g.label, g.trigger_word, g.word_index, g.merge_time,
                        g.start, g.end, g.hands) for g in self._synth.gestures]

    @property
    def warnings(self) -> list[str]:
        """What was dropped or went wrong on the way, as sentences."""
        return list(self._synth.warnings)

    @property
    def timeline(self) -> dict[str, Any]:
        """What ``timeline.json`` holds: words, beats, gestures, dropped, options, timings."""
        return self._synth.timeline()

    def save(self, folder: str | Path, *, video: bool = True, viewer: bool = True,
             progress: bool = False) -> Path:
        """Write the result folder (``motion.bvh``, ``motion.glb``, ``timeline.json``, ...),
        replacing ``folder`` only once everything is written."""
        folder = Path(folder)
        write_outputs(self._synth, folder, video=video, viewer=viewer, progress=progress)
        return folder

    def to_bvh(self, path: str | Path, units: str = "cm") -> Path:
        save_bvh(self.motion, path, units=units)
        return Path(path)

    def to_glb(self, path: str | Path) -> Path:
        """The skinned character with this animation, glTF 2.0 binary (metres)."""
        save_glb(self.motion, path)
        return Path(path)


class Synthesizer:
    """The models loaded once; :meth:`synthesize` for each speech."""

    def __init__(self, models: Models, options: SynthOptions):
        self.models = models
        self.options = options

    @classmethod
    def load(cls, model: str | Path | None = None, library: str | Path | None = None, *,
             options: SynthOptions | None = None, warm: bool = True) -> Synthesizer:
        """Models from the folder ``model`` (default: the packaged demo) with the gesture
        ``library`` (default: the shipped one). ``warm`` builds the retriever now, so the
        first :meth:`synthesize` is as fast as the rest."""
        lib = load_library(library) if library is not None else None
        options = options or SynthOptions()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            models = load_models(model, library=lib)
            if warm:
                warm_up(models, options, retrieval=options.semantic)
        return cls(models, options)

    def synthesize(self, audio: str | Path, transcript: str | Path | None = None, *,
                   text: str | None = None, words: Words | None = None,
                   options: SynthOptions | None = None, **changes: Any) -> Result:
        """Motion for the speech in ``audio``. Words come from ``transcript`` (TextGrid,
        JSON, SRT, VTT or plain text), ``text`` (force-aligned) or ``words``; with none the
        motion follows the rhythm only. ``changes`` override fields of the options, e.g.
        ``seed=3`` or ``semantic=False``."""
        options = options or self.options
        try:
            options = replace(options, **renamed_fields(changes))
        except TypeError as exc:
            raise SemgestError(f"unknown synthesis option: {exc}") from None
        result = synthesize(audio, transcript=transcript, text=text, words=words,
                            models=self.models, options=options)
        return Result(result)
