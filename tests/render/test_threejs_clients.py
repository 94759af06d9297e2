"""three.js, as a client of our files: in headless Chromium, its GLTFLoader and BVHLoader
read the GLB and the BVH we write, find all 51 bones, and stand the character on the floor."""

from __future__ import annotations

import base64
import json

import pytest
from test_viewer import tiny_motion

from fakes.browser import browser_page, evaluate, open_page
from semgest.motion.bvh import save_bvh
from semgest.motion.gltf import glb_bytes
from semgest.render.viewer import three_bundle

FEET = ("LeftAnkle", "RightAnkle", "LeftToe", "RightToe")

# Loads each file, poses it at time 0 with an AnimationMixer, and reports its bones and the
# lowest foot joint (world y, in the file's own unit).
PROBE = """
const T = window.SemgestThree, FILES = JSON.parse(document.getElementById("files").textContent);
const FEET = %s;
function footReport(bones, root) {
  root.updateMatrixWorld(true);
  const named = bones.filter(b => b.name !== "ENDSITE");
  const ys = named.filter(b => FEET.includes(b.name))
    .map(b => b.getWorldPosition(new T.Vector3()).y);
  return { bones: named.length, feet: ys.length, lowestFoot: Math.min(...ys),
           names: named.map(b => b.name) };
}
function poseAtStart(root, clip) {
  const mixer = new T.AnimationMixer(root);
  mixer.clipAction(clip).play();
  mixer.setTime(0);
}
async function probe() {
  const out = {};
  const bytes = Uint8Array.from(atob(FILES.glb), c => c.charCodeAt(0));
  const gltf = await new T.GLTFLoader().parseAsync(bytes.buffer, "");
  let skinned = null;
  gltf.scene.traverse(o => { if (o.isSkinnedMesh) skinned = o; });
  poseAtStart(gltf.scene, gltf.animations[0]);
  out.glb = footReport(skinned.skeleton.bones, gltf.scene);
  out.glb.skinned = true;
  out.glb.clips = gltf.animations.length;
  for (const key of ["bvh_cm", "bvh_m"]) {
    const result = new T.BVHLoader().parse(FILES[key]);
    const root = result.skeleton.bones[0];
    root.skeleton = result.skeleton;  // lets the mixer bind its ".bones[name]" tracks
    poseAtStart(root, result.clip);
    out[key] = footReport(result.skeleton.bones, root);
  }
  return out;
}
probe().then(r => (window.probeDone = r),
             e => (window.probeDone = { error: String(e && e.stack || e) }));
"""


def probe_page(files: dict[str, str]) -> str:
    data = json.dumps(files).replace("<", "\\u003c")
    return ("<!doctype html><meta charset='utf-8'><title>three.js clients</title>"
            f"<script type='application/json' id='files'>{data}</script>"
            f"<script>{three_bundle()}</script>"
            f"<script>{PROBE % json.dumps(list(FEET))}</script>")


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("clients")
    motion = tiny_motion(12, fps=60.0)  # standing in the neutral pose
    save_bvh(motion, folder / "cm.bvh")
    save_bvh(motion, folder / "m.bvh", units="m")
    page = folder / "probe.html"
    page.write_text(probe_page({
        "glb": base64.b64encode(glb_bytes(motion)).decode("ascii"),
        "bvh_cm": (folder / "cm.bvh").read_text(encoding="utf-8"),
        "bvh_m": (folder / "m.bvh").read_text(encoding="utf-8"),
    }), encoding="utf-8")
    with browser_page(320, 240) as (devtools, session):
        open_page(devtools, session, page.as_uri(), ready="window.probeDone")
        result = evaluate(devtools, session, "window.probeDone")
        devtools.pump(0.1)
        result["problems"] = devtools.problems()
    assert "error" not in result, result.get("error")
    return {"motion": motion, **result}


def test_three_js_loads_our_files_without_errors(report):
    assert not report["problems"], report["problems"]
    assert report["glb"]["skinned"] and report["glb"]["clips"] == 1


@pytest.mark.parametrize("kind", ["glb", "bvh_cm", "bvh_m"])
def test_all_51_bones_with_our_names(report, kind):
    names = report["motion"].skeleton.names
    assert len(names) == 51
    assert report[kind]["bones"] == 51 and report[kind]["names"] == names


@pytest.mark.parametrize(("kind", "tolerance"), [("glb", 0.02), ("bvh_cm", 2.0), ("bvh_m", 0.02)])
def test_the_feet_stand_on_the_floor(report, kind, tolerance):
    """Lowest ankle or toe joint within 2 cm of y = 0 (GLB in metres, BVH in its unit)."""
    assert report[kind]["feet"] == len(FEET)
    assert abs(report[kind]["lowestFoot"]) <= tolerance, report[kind]["lowestFoot"]
