"""LoRA fine-tuning of the local retriever (``semgest train retriever``).

Each training row is the same prompt the decoder uses, and the loss is on the answer's
tokens only (the annotated transcript and the closing ``<|im_end|>``). The instruction
prefix with the library listing (~1000 tokens) is identical for every row, so its KV
state is computed once by the *base* model (adapter off) and every batch attends to it;
the decoder does the same at inference, so training and decoding see the same thing, and a
step costs the ~50 tokens of one sentence instead of ~1100.

The adapter is written with peft as ``adapter_model.safetensors`` + ``adapter_config.json``
and our ``retriever.json`` (library, identifiers, progress); a run stopped by
``max_minutes`` or killed resumes from the last checkpoint (weights and step; the Adam
moments restart).
"""

from __future__ import annotations

import json
import math
import random
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file
from tqdm import tqdm
from transformers import DynamicCache

from semgest.errors import SemgestError
from semgest.io_utils import write_text_atomic
from semgest.retrieval.boundary import (
    branch_decisions,
    branch_segment,
    build_branch_trie,
    lay_out,
    packed_mask,
)
from semgest.retrieval.constrained import fresh_cache, unwrap
from semgest.retrieval.corpus import Example
from semgest.retrieval.task import Catalog, answer_segments, prompt_middle, prompt_prefix

STATE_FILE = "retriever.json"
TARGETS = ["q_proj", "k_proj", "v_proj", "o_proj", "gate_proj", "up_proj", "down_proj"]


@dataclass
class TrainConfig:
    """The defaults are the packaged adapter's recipe (about 30 min on 2 CPU cores)."""

    epochs: float = 4.0
    batch_size: int = 8
    learning_rate: float = 1e-3
    rank: int = 32
    alpha: int = 64
    dropout: float = 0.05
    max_minutes: float = 65.0
    checkpoint_every: int = 20  # steps
    seed: int = 0
    scheme: str = "semantic"
    # "decisions": cross-entropy of only the choices the boundary decoder makes (open or go
    # on at each word, then which gesture), gesture-free answer plus packed branches;
    # "lm": the whole annotated answer, for the sequential decoder
    objective: str = "decisions"
    answer_format: str = "label-first"  # the gesture's tokens (boundary.FORMATS)
    lora_layers: float = 0.27  # the top fraction of layers that get LoRA (backward stops there)
    open_weight: float = 2.0  # weight of a boundary that opens a gesture (they are rare)
    save_dtype: str = "float16"  # the adapter as shipped


def encode_row(example: Example, catalog: Catalog, tokenizer) -> tuple[list[int], list[int]]:
    """``(input_ids, labels)`` of the part after the prefix; -100 marks the prompt."""
    def enc(text):
        return tokenizer.encode(text, add_special_tokens=False)

    prompt = enc(example.text + prompt_middle())
    answer = [t for s in answer_segments(example.words, example.gestures, catalog) for t in enc(s)]
    answer.append(tokenizer.convert_tokens_to_ids("<|im_end|>"))
    return prompt + answer, [-100] * len(prompt) + answer


def batches(rows, batch_size: int, rng: random.Random):
    """Shuffled batches of rows of similar length (less padding)."""
    order = sorted(range(len(rows)), key=lambda i: (len(rows[i][0]), rng.random()))
    groups = [order[i:i + batch_size] for i in range(0, len(order), batch_size)]
    rng.shuffle(groups)
    return [[rows[i] for i in g] for g in groups]


def collate(group, pad_id: int):
    width = max(len(ids) for ids, _ in group)
    ids = torch.full((len(group), width), pad_id)
    labels = torch.full((len(group), width), -100)
    mask = torch.zeros((len(group), width), dtype=torch.long)
    for row, (x, y) in enumerate(group):
        ids[row, :len(x)], labels[row, :len(y)], mask[row, :len(x)] = (
            torch.tensor(x), torch.tensor(y), 1)
    return ids, labels, mask


def answer_loss(model, prefix_kv, ids, labels, mask) -> torch.Tensor:
    """Cross-entropy of the answer tokens; logits only where a label is."""
    lm = unwrap(model)
    batch, prefix_len = ids.shape[0], prefix_kv[0][0].shape[2]
    full_mask = torch.cat([torch.ones(batch, prefix_len, dtype=torch.long), mask], dim=1)
    hidden = lm.model(input_ids=ids, attention_mask=full_mask,
                      past_key_values=fresh_cache(prefix_kv, batch), use_cache=True,
                      cache_position=torch.arange(prefix_len, prefix_len + ids.shape[1])
                      ).last_hidden_state
    target = labels[:, 1:]
    keep = target != -100
    logits = lm.lm_head(hidden[:, :-1][keep])
    return torch.nn.functional.cross_entropy(logits, target[keep])


def decision_row(example: Example, catalog: Catalog, tokenizer, trie, fmt: str,
                 open_weight: float = 2.0):
    """One sentence for the ``decisions`` objective: the packed tokens (prompt, gesture-free
    answer, then each gesture's tokens as a branch off its trigger word), each token's
    parent (-1 the first), positions, and the decisions ``(query, candidates, target,
    weight)`` the boundary decoder will make there."""
    def enc(text):
        return tokenizer.encode(text, add_special_tokens=False)

    end = tokenizer.convert_tokens_to_ids("<|im_end|>")
    s = lay_out(example.text, enc, end)
    ids = list(s.ids)
    parents = [-1, *range(len(ids) - 1)]
    positions = list(range(len(ids)))
    openers = list(trie.children)
    after = {}
    for index, gesture_id in example.gestures:
        after.setdefault(index, catalog.by_id[gesture_id])
    decisions = []
    for j, pos in enumerate(s.boundaries):
        entry = after.get(j)
        if entry is None:
            decisions.append((pos, [s.following[j], *openers], 0, 1.0))
            continue
        tokens = enc(branch_segment(entry, fmt))
        decisions.append((pos, [s.following[j], *openers], 1 + openers.index(tokens[0]),
                          open_weight))
        fed, inner = branch_decisions(tokens, trie)
        base = len(ids)
        for k, token in enumerate(fed):
            ids.append(token)
            parents.append(pos if k == 0 else base + k - 1)
            positions.append(pos + 1 + k)
        for k, options, target in inner:
            decisions.append((base + k, options, options.index(target), 1.0))
    return ids, parents, positions, decisions


def pack(group) -> tuple[list[int], list[int], list[int], list[tuple]]:
    """Rows of :func:`decision_row` as ONE sequence (block-diagonal attention), so the
    instruction prefix is attended to without being copied per row."""
    ids, parents, positions, decisions = [], [], [], []
    for x, par, pos, dec in group:
        offset = len(ids)
        ids += x
        parents += [p + offset if p >= 0 else p for p in par]
        positions += pos
        decisions += [(q + offset, c, t, w) for q, c, t, w in dec]
    return ids, parents, positions, decisions


def run_layers(lm, hidden, mask, positions, cache, start: int = 0) -> torch.Tensor:
    """The decoder layers from ``start`` on (``hidden`` entering layer ``start``), normed."""
    model = lm.model
    embeddings = model.rotary_emb(hidden, position_ids=positions)
    for layer in model.layers[start:]:
        hidden = layer(hidden, attention_mask=mask, position_embeddings=embeddings,
                       position_ids=positions, cache=cache, use_cache=True)
    return model.norm(hidden) if start <= len(model.layers) else hidden


def packed_inputs(packed, prefix_len: int):
    ids, parents, positions, _ = packed
    return (torch.tensor([ids]), packed_mask(prefix_len, [parents], len(ids)),
            torch.tensor([positions]) + prefix_len)


@torch.no_grad()
def lower_states(model, prefix_kv, rows, start: int, group: int = 16) -> list[torch.Tensor]:
    """Each row's hidden states entering layer ``start``: the frozen layers below the
    adapter never change, so they run once per row (packed ``group`` at a time), not once
    per step."""
    lm = unwrap(model)
    states = []
    for first in range(0, len(rows), group):
        chunk = rows[first:first + group]
        ids, mask, positions = packed_inputs(pack(chunk), prefix_kv[0][0].shape[2])
        hidden = lm.model.embed_tokens(ids)
        embeddings = lm.model.rotary_emb(hidden, position_ids=positions)
        cache = fresh_cache(prefix_kv)
        for layer in lm.model.layers[:start]:
            hidden = layer(hidden, attention_mask=mask, position_embeddings=embeddings,
                           position_ids=positions, cache=cache, use_cache=True)
        states += list(hidden[0].split([len(r[0]) for r in chunk]))
    return states


def decision_loss(model, prefix_kv, group, lower=None, start: int = 0) -> torch.Tensor:
    """Weighted cross-entropy of the decisions of a batch of :func:`decision_row` rows,
    each over its own few candidates (logits of only those tokens). ``lower``: the rows'
    :func:`lower_states` for layer ``start`` (else the model runs from the embeddings)."""
    lm = unwrap(model)
    packed = pack(group)
    ids, mask, positions = packed_inputs(packed, prefix_kv[0][0].shape[2])
    if lower is None:
        hidden, start = lm.model.embed_tokens(ids), 0
    else:
        hidden = torch.cat(lower)[None]
    hidden = run_layers(lm, hidden, mask, positions, fresh_cache(prefix_kv), start)[0]
    flat = packed[3]
    widest = max(len(d[1]) for d in flat)
    cands = torch.zeros((len(flat), widest), dtype=torch.long)
    valid = torch.zeros((len(flat), widest), dtype=torch.bool)
    for i, (_, options, _, _) in enumerate(flat):
        cands[i, :len(options)] = torch.tensor(options)
        valid[i, :len(options)] = True
    states = hidden[torch.tensor([d[0] for d in flat])]
    logits = torch.einsum("dh,dch->dc", states, lm.lm_head.weight[cands])
    logits = logits.masked_fill(~valid, -1e9)
    targets = torch.tensor([d[2] for d in flat])
    weights = torch.tensor([d[3] for d in flat])
    losses = torch.nn.functional.cross_entropy(logits, targets, reduction="none")
    return (losses * weights).sum() / weights.sum()


def base_prefix_kv(model, tokenizer, catalog: Catalog):
    """The instruction prefix's KV state from the base model (adapter off)."""
    ids = torch.tensor([tokenizer.encode(prompt_prefix(catalog), add_special_tokens=False)])
    cache = DynamicCache()
    with torch.no_grad(), model.disable_adapter():
        unwrap(model).model(input_ids=ids, past_key_values=cache, use_cache=True)
    return [(layer.keys, layer.values) for layer in cache.layers]


def train_lora(model, tokenizer, catalog: Catalog, examples: list[Example], out_dir, *,
               config: TrainConfig | None = None, progress: bool = True,
               extra_state: dict | None = None) -> dict:
    """Fine-tune ``model`` (a plain causal LM) with LoRA; returns the final state dict."""
    config = config or TrainConfig()
    out_dir = Path(out_dir)
    state = _read_state(out_dir)
    from peft import LoraConfig, PeftModel, get_peft_model  # training only: synthesis never

    torch.manual_seed(config.seed)
    if state and (out_dir / "adapter_model.safetensors").is_file():
        model = PeftModel.from_pretrained(model, out_dir, is_trainable=True)
    else:
        lora = LoraConfig(r=config.rank, lora_alpha=config.alpha, lora_dropout=config.dropout,
                          target_modules=TARGETS, task_type="CAUSAL_LM",
                          layers_to_transform=lora_layer_list(model, config.lora_layers))
        model = get_peft_model(model, lora)
        state = {"step": 0, "losses": []}
    prefix_kv = base_prefix_kv(model, tokenizer, catalog)
    pad = tokenizer.convert_tokens_to_ids("<|im_end|>")
    if config.objective == "decisions":
        trie = build_branch_trie(
            catalog, lambda t: tokenizer.encode(t, add_special_tokens=False),
            config.answer_format)
        rows = [decision_row(e, catalog, tokenizer, trie, config.answer_format,
                             config.open_weight) for e in examples]
        first = lora_layer_list(model, config.lora_layers)[0]
        lower = dict(zip(map(id, rows), lower_states(model, prefix_kv, rows, first),
                         strict=True))

        def step_loss(group):
            return decision_loss(model, prefix_kv, group, [lower[id(r)] for r in group], first)
    elif config.objective == "lm":
        rows = [encode_row(e, catalog, tokenizer) for e in examples]

        def step_loss(group):
            return answer_loss(model, prefix_kv, *collate(group, pad))
    else:
        raise SemgestError(f"unknown training objective {config.objective!r}")
    steps_per_epoch = math.ceil(len(rows) / config.batch_size)
    total = max(1, int(config.epochs * steps_per_epoch))
    trainable = [p for p in model.parameters() if p.requires_grad]
    optimizer = torch.optim.AdamW(trainable, lr=config.learning_rate, weight_decay=0.0)
    budget, began = 60 * config.max_minutes, time.monotonic()
    deadline = began + budget

    def progress_made(_) -> float:  # steps or time, whichever runs out first, so the
        return max(state["step"] / total, (time.monotonic() - began) / budget)  # lr decays

    schedule = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda s: _lr_factor(progress_made(s), state["step"], total))
    model.train()
    bar = tqdm(total=total, initial=state["step"], disable=not progress, desc="lora")
    while state["step"] < total and time.monotonic() < deadline:
        epoch = state["step"] // steps_per_epoch
        groups = batches(rows, config.batch_size, random.Random(config.seed + epoch))
        for group in groups[state["step"] % steps_per_epoch:]:
            loss = step_loss(group)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(trainable, 1.0)
            optimizer.step()
            schedule.step()
            optimizer.zero_grad(set_to_none=True)
            state["step"] += 1
            state["losses"].append(round(loss.item(), 4))
            bar.update(1)
            bar.set_postfix(loss=f"{loss.item():.3f}")
            if state["step"] % config.checkpoint_every == 0:
                _checkpoint(model, out_dir, state, config, extra_state)
            if state["step"] >= total or time.monotonic() >= deadline:
                break
    bar.close()
    state["finished"] = state["step"] >= total
    _checkpoint(model, out_dir, state, config, extra_state)
    model.eval()
    return state


def lora_layer_list(model, fraction: float) -> list[int]:
    """The indices of the top ``fraction`` of the decoder layers (at least one)."""
    n = model.config.num_hidden_layers
    keep = max(1, min(n, round(n * fraction)))
    return list(range(n - keep, n))


def _lr_factor(done: float, step: int, total: int) -> float:
    """Linear warm-up over the first steps, then a cosine over the fraction ``done``."""
    warmup = max(1, min(10, total // 20))
    if step < warmup:
        return (step + 1) / warmup
    return 0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * min(1.0, done)))


def _read_state(out_dir: Path) -> dict | None:
    path = out_dir / STATE_FILE
    return json.loads(path.read_text()) if path.is_file() else None


def _checkpoint(model, out_dir: Path, state: dict, config: TrainConfig, extra: dict | None):
    """peft writes adapter safetensors + JSON config; the state file last, so a state
    file always describes weights that are on disk."""
    out_dir.mkdir(parents=True, exist_ok=True)
    model.save_pretrained(out_dir, safe_serialization=True)
    if config.save_dtype != "float32":
        _cast_adapter(out_dir / "adapter_model.safetensors", getattr(torch, config.save_dtype))
    record = {**state, "config": asdict(config), **(extra or {})}
    write_text_atomic(out_dir / STATE_FILE, json.dumps(record, indent=1))


def _cast_adapter(path: Path, dtype) -> None:
    """Rewrite the adapter's tensors in ``dtype`` (half the size; loaded back as float32)."""
    tensors = {k: v.to(dtype).contiguous() for k, v in load_file(str(path)).items()}
    tmp = path.with_suffix(".part")
    save_file(tensors, str(tmp), metadata={"format": "pt"})
    tmp.replace(path)


def read_adapter_state(model_dir) -> dict:
    state = _read_state(Path(model_dir))
    if state is None:
        raise SemgestError(f"no {STATE_FILE} here: not a trained retriever", model_dir)
    return state
