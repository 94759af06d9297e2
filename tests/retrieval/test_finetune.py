"""LoRA fine-tuning on the tiny model: loss falls, the adapter is safetensors + JSON, a
stopped run resumes, and the trained adapter decodes through the constrained path."""

import copy
import json

import torch

from semgest.retrieval.constrained import ConstrainedDecoder
from semgest.retrieval.corpus import Example
from semgest.retrieval.finetune import TrainConfig, encode_row, train_lora
from semgest.retrieval.task import prompt_prefix

EXAMPLES = [Example("a", "train", "I am asking you, not anyone else.", [(3, "point_at_you")]),
            Example("b", "train", "This is a big problem.", [(3, "big")]),
            Example("c", "train", "Let me think about it.", [])]


def test_rows_mask_the_prompt(tokenizer, catalog):
    ids, labels = encode_row(EXAMPLES[1], catalog, tokenizer)
    answer = [t for t in labels if t != -100]
    assert len(ids) == len(labels) and 0 < len(answer) < len(ids)
    assert tokenizer.decode(answer) == "This is a big (01 BIG) problem.<|im_end|>"


def test_train_save_resume_decode(tiny_model, tokenizer, catalog, tmp_path):
    config = TrainConfig(epochs=30, batch_size=3, learning_rate=1e-1, rank=8, alpha=16,
                         checkpoint_every=5, dropout=0.0)
    state = train_lora(tiny_model, tokenizer, catalog, EXAMPLES, tmp_path, config=config,
                       progress=False)
    assert state["finished"] and state["step"] == 30
    assert sum(state["losses"][-5:]) < 0.8 * sum(state["losses"][:5])
    assert (tmp_path / "adapter_model.safetensors").is_file()
    assert json.loads((tmp_path / "adapter_config.json").read_text())["r"] == 8
    from safetensors.torch import load_file

    tensors = load_file(str(tmp_path / "adapter_model.safetensors"))
    assert tensors and all(t.dtype == torch.float16 for t in tensors.values())  # shipped small
    assert all(".layers.1." in name for name in tensors)  # LoRA on the top half only
    saved = json.loads((tmp_path / "retriever.json").read_text())["config"]
    assert saved["objective"] == "decisions" and saved["answer_format"] == "label-first"

    from peft import PeftModel

    model = PeftModel.from_pretrained(tiny_model.get_base_model() if hasattr(
        tiny_model, "get_base_model") else tiny_model, str(tmp_path))
    decoder = ConstrainedDecoder(model, tokenizer, catalog, prompt_prefix(catalog),
                                 prefix_context=model.disable_adapter)
    out = decoder.decode(EXAMPLES[1].text)
    assert out.answer.replace(" (01 BIG)", "").replace(" (00 POINT AT YOU)", "") == (
        EXAMPLES[1].text) or "(" in out.answer


def test_decisions_decode_through_the_boundary_decoder(tiny_model, tokenizer, catalog,
                                                       tmp_path):
    """Trained on the decision objective, the boundary decoder puts the taught gesture at
    the taught word (the fp16 adapter loads back into the float32 model)."""
    from peft import PeftModel

    from semgest.retrieval.boundary import BoundaryDecoder

    config = TrainConfig(epochs=40, batch_size=3, learning_rate=5e-2, rank=8, alpha=16, dropout=0.0,
                         lora_layers=1.0, checkpoint_every=100)
    base = copy.deepcopy(tiny_model)
    train_lora(tiny_model, tokenizer, catalog, EXAMPLES, tmp_path, config=config,
               progress=False)
    model = PeftModel.from_pretrained(base, str(tmp_path))
    decoder = BoundaryDecoder(model, tokenizer, catalog, prompt_prefix(catalog),
                              fmt="label-first", prefix_context=model.disable_adapter)
    out = decoder.decode_many([e.text for e in EXAMPLES])
    assert [[(p.word_index, p.gesture_id) for p in d.placements] for d in out] == [
        e.gestures for e in EXAMPLES]


def test_resume_continues_the_step_count(tiny_model, tokenizer, catalog, tmp_path):
    first = TrainConfig(epochs=2, batch_size=3, rank=4, checkpoint_every=1)
    train_lora(tiny_model, tokenizer, catalog, EXAMPLES, tmp_path, config=first, progress=False)
    from transformers import LlamaForCausalLM

    fresh = LlamaForCausalLM(tiny_model.config)
    more = TrainConfig(epochs=4, batch_size=3, rank=4, checkpoint_every=1)
    state = train_lora(fresh, tokenizer, catalog, EXAMPLES, tmp_path, config=more, progress=False)
    assert state["step"] == 4 and len(state["losses"]) == 4
