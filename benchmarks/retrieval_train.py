"""Fine-tune the local retriever in the background: ``nice python benchmarks/retrieval_train.py
OUT_DIR [MAX_MINUTES] [EPOCHS] [LIBRARY]`` (LIBRARY ``seg`` imports ../shared/data/seg)."""

import sys

from semgest.retrieval.retriever import train_command


def main():
    out = sys.argv[1]
    minutes = float(sys.argv[2]) if len(sys.argv) > 2 else 50.0
    epochs = float(sys.argv[3]) if len(sys.argv) > 3 else 3.0
    library = sys.argv[4] if len(sys.argv) > 4 else None
    if library == "seg":
        from semgest.retrieval.corpus import seg_library

        library = seg_library()
    state = train_command(library, out, max_minutes=minutes, epochs=epochs)
    print("step", state["step"], "finished", state["finished"], "last loss", state["losses"][-1])


if __name__ == "__main__":
    main()
