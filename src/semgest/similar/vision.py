"""High-level filtering (paper Sec. 7.4): ask a vision chat model whether a window shows a
gesture.

For each candidate window five frames spread evenly over about one second are rendered,
sent as PNG images (base64 ``data:`` URLs in ``image_url`` content parts) to an
OpenAI-compatible ``/v1/chat/completions`` endpoint together with the gesture's label,
description and meaning, and the windows answered "yes" are kept. Off by default: no such
model runs offline here. Only the standard library is used for HTTP.

The endpoint comes from the argument or ``$SEMGEST_VISION_URL``, the model from the argument
or ``$SEMGEST_VISION_MODEL``, the key from the argument, ``$SEMGEST_VISION_API_KEY`` or
``$OPENAI_API_KEY`` (none is fine for a local server).
"""

from __future__ import annotations

import base64
import io
import json
import os
import re
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from semgest.errors import SemgestError
from semgest.library.inventory import Gesture
from semgest.motion.files import load_motion
from semgest.motion.motion import Motion
from semgest.motion.retarget import to_default
from semgest.motion.skeletons import default_skeleton
from semgest.render import render_frames
from semgest.similar.match import Match

URL_VARIABLE = "SEMGEST_VISION_URL"
MODEL_VARIABLE = "SEMGEST_VISION_MODEL"
KEY_VARIABLES = ("SEMGEST_VISION_API_KEY", "OPENAI_API_KEY")
DEFAULT_MODEL = "gpt-4o"
RETRY_STATUS = {408, 409, 429, 500, 502, 503, 504}
FRAMES = 5
SYSTEM_PROMPT = (
    "You judge short motion clips of a 3D character (a grey figure with fingers, seen from "
    "the front, so its left hand is on the viewer's right). You get frames spread evenly "
    "over about one second and the description of one semantic gesture. Answer 'yes' if "
    "the frames show that gesture, otherwise 'no', then one short sentence why."
)


def chat_url(base_url: str) -> str:
    """``http://host:8000``, ``.../v1`` or ``.../v1/chat/completions`` -> the chat endpoint."""
    url = base_url.rstrip("/")
    if url.endswith("/chat/completions"):
        return url
    if re.search(r"/v\d+$", url):
        return url + "/chat/completions"
    return url + "/v1/chat/completions"


def gesture_text(gesture: Gesture) -> str:
    """The meta-information the model is asked about."""
    return (f"Gesture: {gesture.label}\nDescription: {gesture.description}\n"
            f"Meaning in context: {gesture.meaning}\n"
            "Do these frames show this gesture? Answer yes or no.")


def window_frames(motion: Motion, start_s: float, end_s: float, count: int = FRAMES
                  ) -> list[int]:
    """``count`` frame indices spread evenly from ``start_s`` to ``end_s``."""
    last = motion.num_frames - 1
    lo = int(np.clip(round(start_s * motion.fps), 0, last))
    hi = int(np.clip(round(end_s * motion.fps), lo, last))
    return np.linspace(lo, hi, count).round().astype(int).tolist()


def png_data_url(image) -> str:
    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def parse_yes(text: str) -> bool:
    """True when the answer starts with yes (after quotes, markdown and spaces)."""
    words = re.findall(r"[a-z]+", text.lower())
    return bool(words) and words[0] in ("yes", "y", "true")


@dataclass
class Verdict:
    match: Match
    keep: bool
    answer: str


@dataclass
class VisionFilter:
    """One chat request per window; ``keep`` the windows answered yes."""

    base_url: str | None = None
    model: str | None = None
    api_key: str | None = None
    timeout: float = 60.0
    retries: int = 2
    backoff: float = 1.0
    frames: int = FRAMES
    size: tuple[int, int] = (320, 320)
    verdicts: list[Verdict] = field(default_factory=list)

    def __post_init__(self) -> None:
        base = self.base_url or os.environ.get(URL_VARIABLE)
        if not base:
            raise SemgestError(f"the vision filter needs an endpoint: --vision-url URL or "
                               f"${URL_VARIABLE}")
        self.url = chat_url(base)
        self.model = self.model or os.environ.get(MODEL_VARIABLE) or DEFAULT_MODEL
        if self.api_key is None:
            self.api_key = next((os.environ[v] for v in KEY_VARIABLES if os.environ.get(v)),
                                None)

    # -- one window -------------------------------------------------------------------------
    def messages(self, images: Sequence, gesture: Gesture) -> list[dict]:
        content = [{"type": "text", "text": gesture_text(gesture)}]
        content += [{"type": "image_url", "image_url": {"url": png_data_url(im)}}
                    for im in images]
        return [{"role": "system", "content": SYSTEM_PROMPT},
                {"role": "user", "content": content}]

    def render(self, motion: Motion, start_s: float, end_s: float) -> list:
        """The frames sent for one window (the window is cut out first, so a long motion
        costs no more than a short one)."""
        frames = window_frames(motion, start_s, end_s, self.frames)
        part = motion.slice(frames[0], frames[-1] + 1)
        return render_frames(part, [f - frames[0] for f in frames], size=self.size)

    def ask(self, motion: Motion, start_s: float, end_s: float, gesture: Gesture) -> str:
        """The model's answer for one window of ``motion``."""
        images = self.render(motion, start_s, end_s)
        body = {"model": self.model, "messages": self.messages(images, gesture),
                "temperature": 0, "max_tokens": 60}
        reply = self._post(body)
        try:
            return str(reply["choices"][0]["message"]["content"] or "")
        except (KeyError, IndexError, TypeError):
            raise SemgestError(f"unexpected reply from the vision endpoint: "
                               f"{json.dumps(reply)[:200]}", self.url) from None

    # -- many windows ----------------------------------------------------------------------
    def filter(self, matches: Sequence[Match], gesture: Gesture,
               load: Callable[[Match], Motion] | None = None) -> list[Match]:
        """The matches answered yes, in their order; every answer is in ``verdicts``."""
        load = load or load_window_motion
        kept = []
        for match in matches:
            answer = self.ask(load(match), match.start_s, match.end_s, gesture)
            verdict = Verdict(match, parse_yes(answer), answer)
            self.verdicts.append(verdict)
            if verdict.keep:
                kept.append(match)
        return kept

    # -- HTTP -------------------------------------------------------------------------------
    def _post(self, body: dict) -> dict:
        headers = {"Content-Type": "application/json"}
        if self.api_key:
            headers["Authorization"] = f"Bearer {self.api_key}"
        data = json.dumps(body).encode()
        last = "no attempt"
        for attempt in range(self.retries + 1):
            if attempt:
                time.sleep(self.backoff * 2 ** (attempt - 1))
            request = urllib.request.Request(self.url, data=data, headers=headers,
                                             method="POST")
            try:
                with urllib.request.urlopen(request, timeout=self.timeout) as response:
                    text = response.read().decode("utf-8", errors="replace")
            except urllib.error.HTTPError as err:
                detail = err.read()[:200].decode("utf-8", errors="replace")
                last = f"HTTP {err.code} {err.reason}: {detail}".strip()
                if err.code not in RETRY_STATUS:
                    break
                continue
            except TimeoutError:
                last = f"no answer within {self.timeout:g} s (timeout)"
                continue
            except urllib.error.URLError as err:
                reason = err.reason
                last = (f"no answer within {self.timeout:g} s (timeout)"
                        if isinstance(reason, TimeoutError)
                        else f"cannot connect ({reason})")
                continue
            except (ConnectionError, OSError) as err:
                last = f"connection failed ({err})"
                continue
            try:
                return json.loads(text)
            except json.JSONDecodeError:
                last = f"the answer is not JSON: {text[:120]!r}"
        tries = f"{attempt + 1} tr{'y' if attempt == 0 else 'ies'}"
        raise SemgestError(f"vision endpoint failed after {tries}: {last}", self.url)


def load_window_motion(match: Match) -> Motion:
    """The motion of a match's file, on the default skeleton (for rendering)."""
    path = Path(match.file)
    if not path.is_file():
        raise SemgestError("the matched motion file is not there", path)
    motion = load_motion(path)
    if motion.skeleton.names != default_skeleton().names:
        motion = to_default(motion)
    return motion
