"""The audio front end (paper Sec. 4.2 and 6.1): speech features at the motion-token rate,
audio beats, transcripts, speech synthesis with exact word timings, and forced alignment.

piper and onnx load only when speech is first synthesised.
"""

# ``align`` the function is not re-exported: it would hide the ``align`` submodule.
from semgest.audio.align import Alignment, align_files
from semgest.audio.beats import audio_beats
from semgest.audio.features import (
    FEATURE_DIM,
    FEATURE_LAYOUT,
    AudioFeatureStats,
    audio_features,
)
from semgest.audio.transcript import (
    Sentence,
    Word,
    Words,
    normalize_word,
    read_transcript,
    split_sentences,
)
from semgest.audio.tts import synthesize, tts_to_files, words_json_path

__all__ = [
    "FEATURE_DIM",
    "FEATURE_LAYOUT",
    "Alignment",
    "AudioFeatureStats",
    "Sentence",
    "Word",
    "Words",
    "align_files",
    "audio_beats",
    "audio_features",
    "normalize_word",
    "read_transcript",
    "split_sentences",
    "synthesize",
    "tts_to_files",
    "words_json_path",
]
