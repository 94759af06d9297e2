"""Ctrl-C of every long-running command: seconds from SIGINT to exit, and what is left.

    PYTHONPATH=src python benchmarks/ctrl_c.py [--only NAME ...] [--json]

Each command runs in a child process (``python -m semgest``) on inputs made here (a long
BVH, tiny training clips, the packaged library) with its own temporary folder; once it is
busy it gets SIGINT. A row passes when it stopped within 2 s, exited with 130, left no
output, no staging or ``.part`` file beside it and nothing in its temporary folder but
the caches that libraries make there on import (:data:`THIRD_PARTY`). Training and the
synthetic corpus keep what they completed (checkpoints, whole clips: a rerun resumes);
the server stops as servers do, with exit status 0.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))  # the shared test fakes (fakes.*), interrupt_tools

from interrupt_tools import exists, free_port, interrupt, listening  # noqa: E402
from semgest.motion import Motion, save_bvh  # noqa: E402
from semgest.motion.skeletons import default_skeleton  # noqa: E402

LIMIT_S = 2.0
# made in $TMPDIR by libraries, interrupted or not: onnxruntime's session id (on import),
# torch's compile cache
THIRD_PARTY = (".ses", "torchinductor_")


def long_bvh(path: Path, minutes: float) -> Path:
    """A slowly turning default-skeleton motion at 60 fps."""
    sk = default_skeleton()
    frames = round(minutes * 60 * 60)
    angle = np.linspace(0, 20 * np.pi, frames)[:, None] * np.linspace(0.1, 1, len(sk))
    q = np.zeros((frames, len(sk), 4))
    q[..., 1], q[..., 3] = np.sin(0.1 * np.sin(angle)), np.cos(0.1 * np.sin(angle))
    save_bvh(Motion(sk, 60.0, np.tile([0.0, 90.0, 0.0], (frames, 1)), q), path)
    return path


def clips(folder: Path) -> Path:
    from fakes.tokenizer import synthetic_motion

    folder.mkdir(parents=True, exist_ok=True)
    for k in range(4):
        save_bvh(synthetic_motion(240, seed=k), folder / f"clip{k}.bvh")
    return folder


def cases(root: Path) -> dict[str, dict]:
    """name -> the command's arguments, what to wait for, and the folder it writes in."""
    out = root / "out"
    bvh = long_bvh(root / "long.bvh", 10)
    data = clips(root / "clips")
    library = REPO / "src" / "semgest" / "library" / "default"
    port = free_port()
    return {
        "render mp4": {"args": ["render", str(bvh), "-o", str(out / "v.mp4")], "wait_s": 8},
        "render frames": {"args": ["render", str(bvh), "-o", str(out / "s.png"), "--frames",
                                   ",".join(str(k) for k in range(0, 36000, 90))],
                          "wait_s": 4},
        "motion convert glb": {"args": ["motion", "convert", str(bvh), str(out / "m.glb")],
                               "wait_s": 3},
        "motion convert fps": {"args": ["motion", "convert", str(bvh), str(out / "m.bvh"),
                                        "--fps", "30"], "wait_s": 5},
        "train tokenizer": {"args": ["train", "tokenizer", "--data", f"folder:{data}",
                                     "--preset", "tiny", "-o", str(out / "tok"),
                                     "--max-steps", "100000"],
                            "ready": exists(out / "tok"), "wait_s": 2, "keeps": ["tok"]},
        "eval motion": {"args": ["eval", "motion", str(bvh), "--reference", str(bvh)],
                        "wait_s": 6},
        "eval synth": {"args": ["eval", "synth", "--data", "corpus:test", "--max-items", "4",
                                "--runs", "10", "--backend", "embedding", "-o",
                                str(out / "eval")], "wait_s": 15, "keeps": ["eval"]},
        "library build": {"args": ["library", "build", str(library), "-o", str(out / "lib")],
                          "ready": exists(out / ".lib.staging-*"), "wait_s": 0.3},
        "data synthetic": {"args": ["data", "synthetic", "-o", str(out / "corpus"),
                                    "--max-clips", "200"], "wait_s": 10, "keeps": ["corpus"]},
        "serve": {"args": ["serve", "--port", str(port), "--results", str(out / "results")],
                  "ready": listening(port), "wait_s": 0.5, "keeps": ["results"], "exit": 0},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="run these cases only")
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        for name, case in cases(root).items():
            if args.only and name not in args.only:
                continue
            out = root / "out"
            out.mkdir(exist_ok=True)
            got = interrupt(case["args"], wait_s=case["wait_s"], ready=case.get("ready"),
                            watch=[out], tmp=root / "tmp" / name.replace(" ", "-"))
            left = [p for p in got.leftovers if not _kept(Path(p), out, case.get("keeps", []))
                    and not any(part.startswith(THIRD_PARTY) for part in Path(p).parts)]
            ok = (got.busy and got.stop_s <= LIMIT_S and got.returncode == case.get("exit", 130)
                  and not left)
            rows.append({"command": name, "stop_s": round(got.stop_s, 2),
                         "returncode": got.returncode, "busy": got.busy, "leftovers": left,
                         "ok": ok})
            print(f"{name:20s} {'ok ' if ok else 'BAD'} stopped in {got.stop_s:5.2f} s, exit "
                  f"{got.returncode}{'' if got.busy else ' (had already finished)'}"
                  f"{', left ' + ', '.join(left) if left else ''}"
                  f"{'' if ok else chr(10) + got.stderr[-600:]}", file=sys.stderr, flush=True)
            for p in sorted(out.iterdir()):
                _remove(p)
    if args.json:
        print(json.dumps({"runs": rows}))


def _kept(path: Path, out: Path, keeps: list[str]) -> bool:
    """A complete file or folder the command keeps on purpose (a training checkpoint, the
    server's results folder), not a staging folder or a ``.part`` file."""
    parts = path.relative_to(out).parts if path.is_relative_to(out) else ()
    partial = any(".part" in p or ".staging-" in p or ".old-" in p for p in parts)
    return bool(parts) and parts[0] in keeps and not partial


def _remove(path: Path) -> None:
    if path.is_dir():
        shutil.rmtree(path)
    else:
        path.unlink()


if __name__ == "__main__":
    main()
