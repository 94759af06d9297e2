"""Fine-tune the local retriever in the background: ``python benchmarks/retrieval_train.py
OUT_DIR [MAX_MINUTES] [EPOCHS] [LIBRARY] [key=value ...]`` (LIBRARY ``seg`` imports
../shared/data/seg, ``default`` the shipped one; key=value sets a TrainConfig field, e.g.
objective=lm answer_format=paper lora_layers=1.0; corpus=FILE trains on another annotated
corpus, e.g. the packaged one plus ``data/retrieval_more_train.jsonl``). One thread;
calibrates the density bias on dev at the end."""

import sys
import time
from dataclasses import fields

import torch

from semgest.retrieval.retriever import train_retriever


def main():
    torch.set_num_threads(1)
    out = sys.argv[1]
    minutes = float(sys.argv[2]) if len(sys.argv) > 2 else 35.0
    epochs = float(sys.argv[3]) if len(sys.argv) > 3 else 5.0
    library = sys.argv[4] if len(sys.argv) > 4 and sys.argv[4] != "default" else None
    if library == "seg":
        from semgest.retrieval.corpus import seg_library

        library = seg_library()
    from semgest.retrieval.finetune import TrainConfig

    types = {f.name: type(getattr(TrainConfig(), f.name)) for f in fields(TrainConfig)}
    pairs = dict(a.split("=", 1) for a in sys.argv[5:])
    calibrate = pairs.pop("calibrate", "1") != "0"
    corpus = pairs.pop("corpus", None)
    overrides = {k: types[k](v) for k, v in pairs.items()}
    began = time.time()
    state = train_retriever(library, out, max_minutes=minutes, epochs=epochs,
                          calibrate=calibrate, corpus_path=corpus, **overrides)
    print("step", state["step"], "finished", state["finished"], "last loss", state["losses"][-1],
          "bias", state.get("bias"), "dev_f1", state.get("dev_f1"),
          f"{time.time() - began:.0f}s", flush=True)


if __name__ == "__main__":
    main()
