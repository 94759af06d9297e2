"""Live mode: gestures streamed as a talking avatar speaks (``semgest live``).

    from semgest.live import live_events, bench
    for event in live_events(models, "Hello there. Three reasons why.", SynthOptions()):
        ...  # SpeechEvent (audio + word times), FramesEvent (motion frames), then the session

:mod:`semgest.live.engine` is the streaming engine (incremental generation, bounded-lookahead
merge, windowed decoding), :mod:`semgest.live.runner` feeds it from text (our TTS) or from an
outside TTS's chunks, :mod:`semgest.live.output` writes JSON lines, BVH lines and WebSocket
messages, :mod:`semgest.live.bench` measures it; :mod:`semgest.commands.live` is the
command.
"""

from semgest.live.bench import bench
from semgest.live.engine import FramesEvent, LiveSession, SpeechEvent
from semgest.live.runner import SpeechChunk, live_events, sentences_of, speech_events

__all__ = ["FramesEvent", "LiveSession", "SpeechChunk", "SpeechEvent", "bench",
           "live_events", "sentences_of", "speech_events"]
