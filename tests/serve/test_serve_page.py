"""The upload page in headless Chromium: choose a recording, submit, watch it finish, and
the job's viewer plays in the page's iframe with no console errors, at 1280 and 400 px."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

import fakes.browser as browser
from fakes.serve import FakeSynthesizer, build_app, served, tone_wav

# The DevTools driver of the viewer's tests, loaded by path (test folders are not packages).

READY = "window.semgestPage && semgestPage.health && semgestPage.health.status === 'ready'"
SCREENSHOTS = os.environ.get("SEMGEST_SCREENSHOTS")  # a folder: keep the page's screenshots


def choose_file(devtools, session, input_id: str, path: Path) -> None:
    handle = devtools.call("Runtime.evaluate", session,
                           expression=f"document.getElementById('{input_id}')")
    devtools.call("DOM.setFileInputFiles", session, files=[str(path)],
                  objectId=handle["result"]["objectId"])


def wait_js(devtools, session, expression: str, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while not browser.evaluate(devtools, session, f"!!({expression})"):
        state = browser.evaluate(devtools, session, "JSON.stringify(window.semgestPage)")
        assert time.monotonic() < deadline, f"not in {timeout} s: {expression}; page: {state}"
        devtools.pump(0.1)


def set_width(devtools, session, width: int, height: int) -> None:
    devtools.call("Emulation.setDeviceMetricsOverride", session, width=width, height=height,
                  deviceScaleFactor=1, mobile=width < 600)
    devtools.pump(0.2)


def layout(devtools, session) -> dict:
    return browser.evaluate(devtools, session, """(() => {
        const box = id => { const r = document.getElementById(id).getBoundingClientRect();
                            return [r.left, r.top, r.right, r.bottom]; };
        return { scrollWidth: document.documentElement.scrollWidth,
                 form: box('jobForm'), result: box('resultCard'), viewer: box('viewer'),
                 submit: box('submit'), links: [...document.querySelectorAll('#downloads a')]
                     .map(a => a.getBoundingClientRect().right) }; })()""")


def keep_screenshot(devtools, session, name: str) -> None:
    if SCREENSHOTS:
        Path(SCREENSHOTS).mkdir(parents=True, exist_ok=True)
        browser.screenshot(devtools, session).save(Path(SCREENSHOTS) / name)


def test_upload_wait_and_play_in_the_page(tmp_path):
    if browser.find_chromium() is None:
        pytest.skip("chromium is not installed (apt-get install chromium)")
    speech = tone_wav(tmp_path / "talk.wav", 1.0)
    not_audio = tmp_path / "notes.wav"
    not_audio.write_text("these are notes, not a recording")
    synth = FakeSynthesizer(seconds=0.6, real_viewer=True)
    app = build_app(tmp_path, synth)
    with served(app) as base, browser.browser_page(1280, 800) as (devtools, session):
        browser.open_page(devtools, session, base + "/", ready=READY)
        keep_screenshot(devtools, session, "page-1280-before.png")
        # A file that is not audio: the server's message shows under the form.
        choose_file(devtools, session, "audio", not_audio)
        browser.evaluate(devtools, session, "document.getElementById('submit').click(), true")
        wait_js(devtools, session, "semgestPage.error")
        refused = browser.evaluate(devtools, session,
                                   "document.getElementById('formError').innerText")
        # The recording: submitted, followed to the end, played in the iframe.
        choose_file(devtools, session, "audio", speech)
        chosen = browser.evaluate(devtools, session,
                                  "document.getElementById('dropName').innerText")
        browser.evaluate(devtools, session, "document.getElementById('submit').click(), true")
        wait_js(devtools, session, "semgestPage.state === 'waiting'")
        wait_js(devtools, session, "semgestPage.state === 'done' && semgestPage.viewerLoaded")
        viewer = "document.getElementById('viewer').contentWindow.semgestViewer"
        wait_js(devtools, session, f"{viewer} && {viewer}.ready", timeout=20)
        drawn = browser.evaluate(devtools, session, f"{viewer}.loaded")
        links = browser.evaluate(devtools, session, """[...document.querySelectorAll(
            '#downloads a')].map(a => a.getAttribute('href').split('/').pop())""")
        wide = layout(devtools, session)
        keep_screenshot(devtools, session, "page-1280-after.png")
        set_width(devtools, session, 400, 820)
        narrow = layout(devtools, session)
        keep_screenshot(devtools, session, "page-400-after.png")
        devtools.pump(0.3)
        problems = devtools.problems()
        urls = browser.requested_urls(devtools)
    assert "notes.wav: not a readable audio file" in refused, refused
    assert chosen == "talk.wav"
    assert drawn, "the viewer in the iframe did not load the character"
    assert links == ["viewer.html", "motion.bvh", "motion.glb", "timeline.json", "preview.mp4"]
    assert not [p for p in problems if "422" not in p], problems  # the refused upload only
    assert all(u.startswith((base, "data:", "blob:", "about:")) for u in urls), urls
    assert len(synth.calls) == 1
    # Side by side when wide; stacked, within 400 px and without sideways scrolling, when narrow.
    assert wide["form"][2] <= wide["result"][0] and wide["scrollWidth"] <= 1280, wide
    assert narrow["form"][3] <= narrow["result"][1], narrow
    assert narrow["scrollWidth"] <= 400 and narrow["viewer"][2] <= 400, narrow
    assert max(narrow["links"]) <= 400 and narrow["submit"][2] <= 400, narrow
    assert narrow["viewer"][2] - narrow["viewer"][0] > 300  # the viewer keeps its width
