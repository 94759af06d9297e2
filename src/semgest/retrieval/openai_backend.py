"""Any OpenAI-compatible chat endpoint as a retriever (vLLM, the official Qwen, GPT).

A remote model cannot be constrained token by token, so its answer is validated and
repaired instead: tags are resolved against the library (identifier, else label), the
answer's words are aligned back to the transcript, and every fix is counted
(``Retrieved.repairs``), with tags that name no gesture dropped. The key comes from
``$SEMGEST_OPENAI_API_KEY`` or ``$OPENAI_API_KEY`` (none is fine for a local server).
Only the standard library is used: one POST to ``{base_url}/chat/completions``.
"""

from __future__ import annotations

import json
import os
import time
import urllib.error
import urllib.request

from semgest.errors import SemgestError
from semgest.retrieval.task import catalog_from_library, chat_messages, parse_answer
from semgest.retrieval.types import Retrieved, few_shot_examples

KEY_VARIABLES = ("SEMGEST_OPENAI_API_KEY", "OPENAI_API_KEY")
RETRY_STATUS = {408, 409, 429, 500, 502, 503, 504}


def api_key() -> str | None:
    return next((os.environ[v] for v in KEY_VARIABLES if os.environ.get(v)), None)


class OpenAIRetriever:
    def __init__(self, library, *, base_url: str | None = None, model: str | None = None,
                 mode: str = "few", timeout: float = 60.0, retries: int = 3,
                 backoff: float = 1.0, shots: int = 4):
        self.base_url = (base_url or os.environ.get("OPENAI_BASE_URL")
                         or "https://api.openai.com/v1").rstrip("/")
        if not model:
            raise SemgestError("the openai backend needs --model NAME")
        self.model, self.timeout, self.retries, self.backoff = model, timeout, retries, backoff
        self.catalog = catalog_from_library(library)
        self.shots = few_shot_examples(library, self.catalog, shots) if mode == "few" else []

    def retrieve(self, text: str) -> Retrieved:
        started = time.perf_counter()
        answer = self.complete(chat_messages(self.catalog, text, self.shots))
        parsed = parse_answer(answer, text, self.catalog)
        return Retrieved(parsed.placements, answer, time.perf_counter() - started,
                         tags=parsed.tags, exact=parsed.exact, repairs=parsed.repairs,
                         notes=parsed.notes)

    def complete(self, messages: list[dict]) -> str:
        body = json.dumps({"model": self.model, "messages": messages, "temperature": 0,
                           "max_tokens": 1024}).encode()
        headers = {"Content-Type": "application/json"}
        key = api_key()
        if key:
            headers["Authorization"] = f"Bearer {key}"
        request = urllib.request.Request(f"{self.base_url}/chat/completions", data=body,
                                         headers=headers, method="POST")
        reply = self._send_with_retries(request)
        try:
            return reply["choices"][0]["message"]["content"] or ""
        except (KeyError, IndexError, TypeError) as err:
            raise SemgestError(f"unexpected reply from {self.base_url}: {str(reply)[:200]}"
                               ) from err

    def _send_with_retries(self, request) -> dict:
        last = None
        for attempt in range(self.retries + 1):
            if attempt:
                time.sleep(self.backoff * 2 ** (attempt - 1))
            try:
                with urllib.request.urlopen(request, timeout=self.timeout) as response:
                    return json.loads(response.read().decode())
            except urllib.error.HTTPError as err:
                last = f"HTTP {err.code}: {err.read()[:200]!r}"
                if err.code not in RETRY_STATUS:
                    break
            except (urllib.error.URLError, TimeoutError, ConnectionError) as err:
                last = str(getattr(err, "reason", err))
            except json.JSONDecodeError as err:
                last = f"not JSON: {err}"
        raise SemgestError(f"chat endpoint failed after {self.retries + 1} tries: {last}",
                           self.base_url)
