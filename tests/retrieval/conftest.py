"""Tiny stand-ins for the retrieval tests: a byte-level BPE tokenizer trained in
milliseconds on library text, a randomly initialised 2-layer Llama, a small catalog."""

from __future__ import annotations

import pytest
import torch

from semgest.retrieval.task import Catalog, Entry

LABELS = ["POINT AT YOU", "BIG", "SMALL", "NO", "COUNT ONE", "STOP", "SHRUG", "WAVE HELLO",
          "THINK", "ME"]
TEXT = ("I am asking you, not anyone else. This is a big problem and a small one. "
        "No, stop it. We count one by one. Hello there! Let me think about it. ")


@pytest.fixture(scope="session")
def catalog() -> Catalog:
    codes = [f"{i // 4}{i % 4}" for i in range(len(LABELS))]
    return Catalog([Entry(c, label, label.lower().replace(" ", "_"))
                    for c, label in zip(codes, LABELS, strict=True)], name="tiny")


@pytest.fixture(scope="session")
def tokenizer(catalog):
    from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers
    from transformers import PreTrainedTokenizerFast

    bpe = Tokenizer(models.BPE())
    bpe.pre_tokenizer = pre_tokenizers.ByteLevel(add_prefix_space=False)
    bpe.decoder = decoders.ByteLevel()
    trainer = trainers.BpeTrainer(vocab_size=400, special_tokens=["<|im_start|>", "<|im_end|>"],
                                  initial_alphabet=pre_tokenizers.ByteLevel.alphabet())
    corpus = [TEXT * 3, catalog.listing(), *(e.tag for e in catalog.entries)]
    bpe.train_from_iterator(corpus, trainer)
    return PreTrainedTokenizerFast(tokenizer_object=bpe, eos_token="<|im_end|>",
                                   bos_token="<|im_start|>", pad_token="<|im_end|>")


@pytest.fixture
def tiny_model(tokenizer):
    from transformers import LlamaConfig, LlamaForCausalLM

    torch.manual_seed(0)
    config = LlamaConfig(vocab_size=len(tokenizer), hidden_size=32, intermediate_size=64,
                         num_hidden_layers=2, num_attention_heads=4, num_key_value_heads=2,
                         max_position_embeddings=2048, tie_word_embeddings=True,
                         initializer_range=0.3)  # logits big enough to learn from
    return LlamaForCausalLM(config).eval()
