"""A whole ``semgest synth`` (the packaged demo models, the local LLM retriever with its
LoRA adapter, every output including the MP4 and the viewer) under a socket audit hook:
prints each connection or address lookup attempted, and exits 1 if there was any.

    PYTHONPATH=src python benchmarks/socket_audit.py [--seconds 20]

The hub switches are turned on (``HF_HUB_OFFLINE=0``), so the check does not rest on them.
``tests/fuzz/test_no_network.py`` does the same with tiny models in the suite.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

ATTEMPTS: list[tuple[str, tuple]] = []


def _audit(event: str, args) -> None:
    if event in ("socket.connect", "socket.getaddrinfo", "socket.sendto"):
        ATTEMPTS.append((event, args))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="speech length (the "
                        "packaged sample, cut)")
    args = parser.parse_args()
    os.environ["HF_HUB_OFFLINE"] = os.environ["TRANSFORMERS_OFFLINE"] = "0"
    import soundfile as sf

    from semgest.cli import main as semgest_main
    from semgest.synth.models import SAMPLE_SPEECH

    with tempfile.TemporaryDirectory() as scratch:
        samples, rate = sf.read(str(SAMPLE_SPEECH))
        wav = Path(scratch) / "speech.wav"
        sf.write(str(wav), samples[: int(args.seconds * rate)], rate)
        sys.addaudithook(_audit)  # from here on: imports, model loading, synthesis, outputs
        status = semgest_main(["synth", str(wav), "--text", "Hello everyone, and thank you "
                               "for coming. I want to show you three things today.",
                               "-o", str(Path(scratch) / "out")])
        written = sorted(p.name for p in (Path(scratch) / "out").iterdir())
    print(f"synth exit {status}; wrote {', '.join(written)}")
    for event, detail in ATTEMPTS:
        print(f"  {event}: {detail!r}"[:300])
    print(f"{len(ATTEMPTS)} network attempts")
    sys.exit(1 if ATTEMPTS or status else 0)


if __name__ == "__main__":
    main()
