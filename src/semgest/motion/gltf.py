"""glTF 2.0 binary (GLB) out and in: the skeleton as nodes, a skinned character, one animation.

Units follow glTF: metres, Y up, the character facing +Z (our motion's own convention, so
only the unit changes). Joint nodes keep the skeleton's names; their rest rotation is the
identity, so the bind pose is the rest pose. The animation has the root's translation and
every joint's rotation, LINEAR, one key per frame. Reading accepts our files and other
skinned, animated GLBs, and resamples their animation onto a uniform frame grid.
"""

from __future__ import annotations

import itertools
import struct
import tempfile
from pathlib import Path

import numpy as np
import pygltflib
from scipy.spatial.transform import Rotation, Slerp

from semgest.errors import MotionFormatError, SemgestError
from semgest.io_utils import atomic_path
from semgest.motion.character import build_character
from semgest.motion.motion import Motion
from semgest.motion.skeleton import POSITION_CHANNELS, Skeleton
from semgest.motion.skeletons import JOINT_CHANNELS, ROOT_CHANNELS

CM_PER_M = 100.0
EXTRAS_KEY = "semgest"
# Character colour: a modest neutral grey, slightly rough, not metallic.
_SKIN_RGBA = [0.62, 0.62, 0.64, 1.0]
# Reading limits, so that a hostile file cannot ask for gigabytes.
MAX_FILE_BYTES = 1 << 30
MAX_FRAMES = 2_000_000
MAX_FRAME_VALUES = 40_000_000  # frames x joints
MAX_JOINTS = 4096

_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_DTYPES = {
    pygltflib.BYTE: np.int8, pygltflib.UNSIGNED_BYTE: np.uint8,
    pygltflib.SHORT: np.int16, pygltflib.UNSIGNED_SHORT: np.uint16,
    pygltflib.UNSIGNED_INT: np.uint32, pygltflib.FLOAT: np.float32,
}


# == writing ================================================================================
class _Blob:
    """The binary chunk and its buffer views and accessors, one view per accessor. The
    bytes go to an unnamed temporary file as each array is added (a long animation is
    never held whole in memory; the file disappears with the process, however it ends)."""

    def __init__(self) -> None:
        self.file = tempfile.TemporaryFile()  # noqa: SIM115 - closed by chunks(), or GC
        self.size = 0
        self.views: list[pygltflib.BufferView] = []
        self.accessors: list[pygltflib.Accessor] = []

    def add(self, array: np.ndarray, kind: str, *, target: int | None = None,
            bounds: bool = False) -> int:
        array = np.ascontiguousarray(array)
        component = {np.dtype(np.float32): pygltflib.FLOAT,
                     np.dtype(np.uint16): pygltflib.UNSIGNED_SHORT,
                     np.dtype(np.uint32): pygltflib.UNSIGNED_INT}[array.dtype]
        data = array.astype(array.dtype.newbyteorder("<"), copy=False).tobytes()
        self.views.append(pygltflib.BufferView(buffer=0, byteOffset=self.size,
                                               byteLength=len(data), target=target))
        self.file.write(data + b"\0" * (-len(data) % 4))
        self.size += len(data) + (-len(data) % 4)
        rows = array.reshape(len(array), -1)
        accessor = pygltflib.Accessor(bufferView=len(self.views) - 1, componentType=component,
                                      count=len(array), type=kind)
        if bounds:
            accessor.min = [float(x) for x in rows.min(axis=0)]
            accessor.max = [float(x) for x in rows.max(axis=0)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1

    def chunks(self, size: int = 3 << 20):
        """The bytes written, ``size`` at a time; closes the file at the end."""
        with self.file:
            self.file.seek(0)
            while chunk := self.file.read(size):
                yield chunk



def glb_bytes(motion: Motion, *, character: bool = True) -> bytes:
    """``motion`` as one GLB: joint nodes, a skin, the skinned character, one animation."""
    return b"".join(glb_pieces(motion, character=character))


def glb_pieces(motion: Motion, *, character: bool = True):
    """:func:`glb_bytes` as the pieces that make it up, in order (the binary chunk a few
    MB at a time), so that a long motion can be written without holding it whole. All
    checks run before the first piece comes."""
    gltf, blob = _gltf(motion, character)
    # The GLB container as pygltflib's save_to_bytes lays it out: a 12-byte header, the
    # JSON chunk padded with spaces so that the binary data starts aligned, the BIN chunk.
    text = gltf.gltf_to_json(separators=(",", ":"), indent=None).encode("utf-8")
    text += b" " * (-(12 + len(text)) % gltf.required_alignment())
    length = 12 + 2 * 8 + len(text) + blob.size
    head = [pygltflib.MAGIC, struct.pack("<III", pygltflib.GLTF_VERSION, length, len(text)),
            pygltflib.JSON.encode("utf-8"), text, struct.pack("<I", blob.size),
            pygltflib.BIN.encode("utf-8")]
    return itertools.chain(head, blob.chunks())


def _gltf(motion: Motion, character: bool) -> tuple[pygltflib.GLTF2, _Blob]:
    _check_writable(motion)
    skel = motion.skeleton
    blob = _Blob()
    nodes = _joint_nodes(motion)
    mesh_node = None
    meshes, materials = [], []
    rest_m = skel.rest_positions() / CM_PER_M
    inverse_bind = np.tile(np.eye(4), (len(skel), 1, 1))
    inverse_bind[:, :3, 3] = -rest_m
    # glTF matrices are column-major: the transpose of each, flattened row by row.
    bind_accessor = blob.add(inverse_bind.transpose(0, 2, 1).astype(np.float32), "MAT4")
    skin = pygltflib.Skin(name="skeleton", joints=list(range(len(skel))), skeleton=0,
                          inverseBindMatrices=bind_accessor)
    if character:
        meshes.append(_character_mesh(skel, blob))
        materials.append(pygltflib.Material(
            name="neutral grey",
            pbrMetallicRoughness=pygltflib.PbrMetallicRoughness(
                baseColorFactor=_SKIN_RGBA, metallicFactor=0.0, roughnessFactor=0.75)))
        mesh_node = len(nodes)
        nodes.append(pygltflib.Node(name="character", mesh=0, skin=0))
    gltf = pygltflib.GLTF2(
        asset=pygltflib.Asset(version="2.0", generator="semgest"),
        scene=0,
        scenes=[pygltflib.Scene(nodes=[0] + ([mesh_node] if mesh_node is not None else []))],
        nodes=nodes, skins=[skin], meshes=meshes, materials=materials,
        animations=[_animation(motion, blob)],
    )
    gltf.accessors = blob.accessors
    gltf.bufferViews = blob.views
    gltf.buffers = [pygltflib.Buffer(byteLength=blob.size)]
    return gltf, blob


def save_glb(motion: Motion, path: str | Path, *, character: bool = True) -> None:
    """Write ``motion`` as GLB, atomically: the file is complete or absent."""
    try:
        pieces = glb_pieces(motion, character=character)
    except MotionFormatError:
        raise
    except SemgestError as exc:
        raise MotionFormatError(exc.reason, path) from None
    with atomic_path(path) as tmp, tmp.open("wb") as out:
        out.writelines(pieces)


def _check_writable(motion: Motion) -> None:
    skel = motion.skeleton
    if motion.num_frames == 0:
        raise SemgestError("motion has no frames, nothing to write")
    # joint by joint: no temporary the size of a long motion's rotations
    arrays = [*motion.rotations.swapaxes(0, 1), motion.root_translation, skel.offsets,
              *skel.end_sites.values()]
    if motion.local_translations is not None:
        arrays += list(motion.local_translations.swapaxes(0, 1))
    if not all(np.isfinite(a).all() for a in arrays):
        raise SemgestError("motion has NaN or inf values, refusing to write")
    if any(np.any(np.linalg.norm(q, axis=-1) < 1e-8) for q in motion.rotations.swapaxes(0, 1)):
        raise SemgestError("motion has zero-length rotation quaternions")


def _joint_nodes(motion: Motion) -> list[pygltflib.Node]:
    skel = motion.skeleton
    nodes = []
    for j, name in enumerate(skel.names):
        offset = motion.root_translation[0] if j == 0 else skel.offsets[j]
        extras = {"channels": list(skel.channels[j])}
        if j in skel.end_sites:
            extras["end_site"] = [float(x) for x in skel.end_sites[j] / CM_PER_M]
        nodes.append(pygltflib.Node(
            name=name, children=skel.children(j),
            translation=[float(x) for x in offset / CM_PER_M], extras={EXTRAS_KEY: extras}))
    return nodes


def _character_mesh(skel: Skeleton, blob: _Blob) -> pygltflib.Mesh:
    mesh = build_character(skel)
    index_type = np.uint16 if len(mesh.vertices) < 65535 else np.uint32
    attributes = pygltflib.Attributes(
        POSITION=blob.add((mesh.vertices / CM_PER_M).astype(np.float32), "VEC3",
                          target=pygltflib.ARRAY_BUFFER, bounds=True),
        NORMAL=blob.add(mesh.normals.astype(np.float32), "VEC3", target=pygltflib.ARRAY_BUFFER),
        JOINTS_0=blob.add(mesh.joints.astype(np.uint16), "VEC4", target=pygltflib.ARRAY_BUFFER),
        WEIGHTS_0=blob.add(mesh.weights.astype(np.float32), "VEC4",
                           target=pygltflib.ARRAY_BUFFER),
    )
    indices = blob.add(mesh.triangles.reshape(-1).astype(index_type), "SCALAR",
                       target=pygltflib.ELEMENT_ARRAY_BUFFER)
    primitive = pygltflib.Primitive(attributes=attributes, indices=indices, material=0,
                                    mode=pygltflib.TRIANGLES)
    return pygltflib.Mesh(name="character", primitives=[primitive])


def _animation(motion: Motion, blob: _Blob) -> pygltflib.Animation:
    times = (np.arange(motion.num_frames) / motion.fps).astype(np.float32)
    time_accessor = blob.add(times, "SCALAR", bounds=True)
    samplers, channels = [], []

    def animate(node: int, path: str, values: np.ndarray, kind: str) -> None:
        samplers.append(pygltflib.AnimationSampler(
            input=time_accessor, output=blob.add(values.astype(np.float32), kind),
            interpolation="LINEAR"))
        channels.append(pygltflib.AnimationChannel(
            sampler=len(samplers) - 1,
            target=pygltflib.AnimationChannelTarget(node=node, path=path)))

    animate(0, "translation", motion.root_translation / CM_PER_M, "VEC3")
    for j in range(motion.rotations.shape[1]):  # joint by joint: no float64 copy of all
        animate(j, "rotation", _continuous_unit_quaternions(motion.rotations[:, j]), "VEC4")
    if motion.local_translations is not None:
        moved = np.abs(motion.local_translations - motion.skeleton.offsets).max(axis=0)
        for j in np.flatnonzero(moved.max(axis=1) > 1e-9):
            if j > 0:
                animate(int(j), "translation", motion.local_translations[:, j] / CM_PER_M,
                        "VEC3")
    return pygltflib.Animation(name="motion", samplers=samplers, channels=channels,
                               extras={EXTRAS_KEY: {"fps": float(motion.fps)}})


def _continuous_unit_quaternions(quats: np.ndarray) -> np.ndarray:
    """Unit quaternions with each frame in the hemisphere of the one before (q and -q are one
    rotation), so that interpolating between keys never takes the long way round."""
    q = quats / np.linalg.norm(quats, axis=-1, keepdims=True)
    dots = np.sum(q[1:] * q[:-1], axis=-1)
    signs = np.cumprod(np.where(dots < 0, -1.0, 1.0), axis=0)
    q[1:] *= signs[..., None]
    return q


# == reading ================================================================================
def load_glb(path: str | Path) -> Motion:
    """A GLB's skinned skeleton and its first animation as a :class:`Motion` (cm, uniform fps).

    Joints are the first skin's joints (plus any nodes between them); their rest offsets
    are the nodes' translations, scaled to centimetres by the nodes' uniform scales.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise MotionFormatError(f"cannot read: {exc.strerror or exc}", path) from None
    if size > MAX_FILE_BYTES:
        raise MotionFormatError(f"file is {size} bytes, more than a GLB motion may be", path)
    data = path.read_bytes()
    if len(data) < 20 or data[:4] != b"glTF":
        raise MotionFormatError("not a GLB file (no 'glTF' header)", path)
    try:
        gltf = pygltflib.GLTF2.load_from_bytes(data)
    except Exception as exc:  # pygltflib raises many kinds for a malformed container
        raise MotionFormatError(f"malformed GLB: {exc}", path) from None
    try:
        return _GlbReader(gltf, path).motion()
    except (MotionFormatError, SemgestError):
        raise
    except (TypeError, ValueError, KeyError, IndexError, AttributeError) as exc:
        raise MotionFormatError(f"malformed glTF data: {exc}", path) from None


class _GlbReader:
    def __init__(self, gltf: pygltflib.GLTF2, path: Path):
        self.gltf = gltf
        self.path = path
        self.blob = gltf.binary_blob() or b""
        self.nodes = gltf.nodes or []

    def fail(self, message: str) -> MotionFormatError:
        return MotionFormatError(message, self.path)

    # -- accessors -----------------------------------------------------------------------
    def accessor(self, index: object, kind: str | tuple[str, ...]) -> np.ndarray:
        """Accessor ``index`` as float64 ``[count, components]`` (normalised integers scaled)."""
        accessors = self.gltf.accessors or []
        if not isinstance(index, int) or not 0 <= index < len(accessors):
            raise self.fail(f"accessor {index!r} does not exist")
        acc = accessors[index]
        kinds = (kind,) if isinstance(kind, str) else kind
        if acc.type not in kinds:
            raise self.fail(f"accessor {index} is {acc.type}, expected {' or '.join(kinds)}")
        if acc.sparse is not None:
            raise self.fail(f"accessor {index} is sparse, which is not supported")
        dtype = _DTYPES.get(acc.componentType)
        count = acc.count
        if dtype is None or not isinstance(count, int) or count < 0:
            raise self.fail(f"accessor {index} has a bad component type or count")
        if acc.bufferView is None:
            return np.zeros((count, _COMPONENTS[acc.type]))
        raw = self._view_rows(index, acc, np.dtype(dtype).newbyteorder("<"), count)
        values = raw.astype(np.float64)
        if acc.normalized and dtype is not np.float32:
            info = np.iinfo(dtype)
            values = np.maximum(values / info.max, -1.0)
        if not np.isfinite(values).all():
            raise self.fail(f"accessor {index} has NaN or infinite values")
        return values

    def _view_rows(self, index: int, acc: pygltflib.Accessor, dtype: np.dtype,
                   count: int) -> np.ndarray:
        views = self.gltf.bufferViews or []
        if not isinstance(acc.bufferView, int) or not 0 <= acc.bufferView < len(views):
            raise self.fail(f"accessor {index} points at a missing buffer view")
        view = views[acc.bufferView]
        if view.buffer != 0:
            raise self.fail(f"accessor {index} is not in the GLB's binary chunk")
        width = _COMPONENTS[acc.type]
        row_bytes = dtype.itemsize * width
        stride = view.byteStride or row_bytes
        start = (view.byteOffset or 0) + (acc.byteOffset or 0)
        needed = 0 if count == 0 else stride * (count - 1) + row_bytes
        view_end = (view.byteOffset or 0) + (view.byteLength or 0)
        if stride < row_bytes or start < 0 or start + needed > min(view_end, len(self.blob)):
            raise self.fail(f"accessor {index} reaches outside its buffer view")
        if count == 0:
            return np.zeros((0, width))
        rows = np.lib.stride_tricks.as_strided(
            np.frombuffer(self.blob, dtype=np.uint8, count=needed, offset=start),
            shape=(count, row_bytes), strides=(stride, 1))
        return np.frombuffer(rows.copy().tobytes(), dtype=dtype).reshape(count, width)

    # -- skeleton ------------------------------------------------------------------------
    def joint_nodes(self) -> list[int]:
        """Skin joints and the nodes between them, parents first, one root."""
        skins = self.gltf.skins or []
        if not skins or not skins[0].joints:
            raise self.fail("the GLB has no skin, so no skeleton to read")
        if len(self.nodes) > 100 * MAX_JOINTS:
            raise self.fail(f"the GLB has {len(self.nodes)} nodes, too many")
        parent = {}
        for i, node in enumerate(self.nodes):
            for c in node.children or []:
                if not isinstance(c, int) or not 0 <= c < len(self.nodes) or c in parent:
                    raise self.fail(f"node {i} has a bad or shared child {c!r}")
                parent[c] = i
        joints = set()
        for j in skins[0].joints:
            if not isinstance(j, int) or not 0 <= j < len(self.nodes):
                raise self.fail(f"skin joint {j!r} is not a node")
            joints.add(j)
        chains = {j: self._ancestors(j, parent) for j in joints}
        roots = [j for j in joints if not any(a in joints for a in chains[j])]
        if len(roots) > 1:
            shared = [a for a in chains[roots[0]] if all(a in chains[r] for r in roots)]
            if not shared:
                raise self.fail("the skin's joints form several separate trees")
            roots = [shared[0]]
        root = roots[0]
        for j in list(joints):  # nodes between a joint and the root belong to the skeleton
            for a in chains[j]:
                if a == root:
                    break
                joints.add(a)
        joints.add(root)
        if len(joints) > MAX_JOINTS:
            raise self.fail(f"the skin has {len(joints)} joints, more than {MAX_JOINTS}")
        self.parent, self.root = parent, root
        order, stack = [], [root]
        while stack:  # depth first, children in file order
            n = stack.pop()
            order.append(n)
            stack.extend(c for c in reversed(self.nodes[n].children or []) if c in joints)
        return order

    def _ancestors(self, node: int, parent: dict[int, int]) -> list[int]:
        out, seen = [], {node}
        while node in parent:
            node = parent[node]
            if node in seen:
                raise self.fail("the node hierarchy has a cycle")
            seen.add(node)
            out.append(node)
        return out

    def rest(self, n: int) -> tuple[np.ndarray, np.ndarray, float]:
        """A node's rest translation (m), rotation (xyzw) and uniform scale."""
        node = self.nodes[n]
        if node.matrix is not None and node.matrix != [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0,
                                                       0, 0, 0, 1]:
            m = np.asarray(node.matrix, dtype=np.float64)
            if m.shape != (16,) or not np.isfinite(m).all():
                raise self.fail(f"node {node.name or n!r} has a bad matrix")
            m = m.reshape(4, 4).T
            scales = np.linalg.norm(m[:3, :3], axis=0)
            if np.any(scales <= 1e-12):
                raise self.fail(f"node {node.name or n!r} has a degenerate matrix")
            return m[:3, 3], Rotation.from_matrix(m[:3, :3] / scales).as_quat(), \
                self._uniform(scales, n)
        t = self._vector(node.translation, 3, [0.0, 0.0, 0.0], n)
        r = self._vector(node.rotation, 4, [0.0, 0.0, 0.0, 1.0], n)
        s = self._vector(node.scale, 3, [1.0, 1.0, 1.0], n)
        if np.linalg.norm(r) < 1e-8:
            raise self.fail(f"node {node.name or n!r} has a zero rotation")
        return t, r / np.linalg.norm(r), self._uniform(s, n)

    def _vector(self, value: object, size: int, default: list[float], n: int) -> np.ndarray:
        v = np.asarray(default if value is None else value, dtype=np.float64)
        if v.shape != (size,) or not np.isfinite(v).all():
            raise self.fail(f"node {self.nodes[n].name or n!r} has a bad transform")
        return v

    def _uniform(self, scale: np.ndarray, n: int) -> float:
        if np.ptp(scale) > 1e-4 * np.abs(scale).max() or scale[0] <= 0:
            raise self.fail(f"node {self.nodes[n].name or n!r} has a non-uniform or "
                            "negative scale, which motion cannot represent")
        return float(scale[0])

    def above_root(self) -> tuple[np.ndarray, np.ndarray, float]:
        """The world transform of the root's parent: translation, rotation, uniform scale."""
        t, r, s = np.zeros(3), Rotation.identity(), 1.0
        for a in reversed(self._ancestors(self.root, self.parent)):
            at, ar, as_ = self.rest(a)
            t = t + s * r.apply(at)
            r = r * Rotation.from_quat(ar)
            s *= as_
        return t, r.as_quat(), s

    # -- motion --------------------------------------------------------------------------
    def motion(self) -> Motion:
        order = self.joint_nodes()
        index = {n: k for k, n in enumerate(order)}
        names = self._names(order)
        parents = [-1] + [index[self.parent[n]] for n in order[1:]]
        rests = [self.rest(n) for n in order]
        # A node's scale multiplies its children's translations: fold it into the offsets.
        base_t, base_r, base_s = self.above_root()
        frame_scale = np.empty(len(order))
        for k, (_, _, s) in enumerate(rests):
            frame_scale[k] = (base_s if parents[k] < 0 else frame_scale[parents[k]]) * s
        offset_scale = np.array([base_s if p < 0 else frame_scale[p] for p in parents])
        times, tracks = self.tracks(index)
        fps = self.frame_rate(times)
        grid = self.frame_grid(times, fps, len(order))

        rotations = np.empty((len(grid), len(order), 4))
        translations = np.empty((len(grid), len(order), 3))
        for k, (t, r, _) in enumerate(rests):
            rotations[:, k] = self.sample(tracks.get((k, "rotation")), grid, r, rotation=True)
            translations[:, k] = self.sample(tracks.get((k, "translation")), grid, t)
        translations *= offset_scale[None, :, None] * CM_PER_M
        root = Rotation.from_quat(base_r)
        translations[:, 0] = base_t * CM_PER_M + root.apply(translations[:, 0])
        rotations[:, 0] = (root * Rotation.from_quat(rotations[:, 0])).as_quat()
        offsets = np.array([t * s * CM_PER_M for (t, _, _), s in zip(rests, offset_scale,
                                                                     strict=True)])
        offsets[0] = translations[0, 0]
        moved = np.abs(translations[:, 1:] - offsets[1:]).max(initial=0.0) > 1e-4
        skeleton = Skeleton(names, parents, offsets, self._channels(order, moved),
                            self._end_sites(order, frame_scale))
        return Motion(skeleton, fps, translations[:, 0].copy(), rotations,
                      translations if moved else None)

    def _names(self, order: list[int]) -> list[str]:
        names, used = [], set()
        for n in order:
            name = self.nodes[n].name if isinstance(self.nodes[n].name, str) else ""
            name = name or f"joint{n}"
            while name in used:  # glTF allows duplicate names; a skeleton does not
                name = f"{name}_{n}"
            used.add(name)
            names.append(name)
        return names

    def _extras(self, n: int) -> dict:
        extras = self.nodes[n].extras
        ours = extras.get(EXTRAS_KEY) if isinstance(extras, dict) else None
        return ours if isinstance(ours, dict) else {}

    def _channels(self, order: list[int], moved: bool) -> list[tuple[str, ...]]:
        out = []
        for k, n in enumerate(order):
            stored = self._extras(n).get("channels")
            default = ROOT_CHANNELS if k == 0 or moved else JOINT_CHANNELS
            valid = isinstance(stored, list) and all(isinstance(c, str) for c in stored)
            channels = tuple(stored) if valid else default
            if moved and not any(c in POSITION_CHANNELS for c in channels):
                channels = ROOT_CHANNELS
            out.append(channels)
        return out

    def _end_sites(self, order: list[int], frame_scale: np.ndarray) -> dict[int, np.ndarray]:
        sites = {}
        for k, n in enumerate(order):
            site = self._extras(n).get("end_site")
            try:
                offset = np.asarray(site, dtype=np.float64)
            except (TypeError, ValueError):
                continue
            if site is not None and offset.shape == (3,) and np.isfinite(offset).all():
                sites[k] = offset * frame_scale[k] * CM_PER_M
        return sites

    def tracks(self, index: dict[int, int]) -> tuple[list[np.ndarray], dict]:
        """Key times and values of the first animation's channels on skeleton joints."""
        animations = self.gltf.animations or []
        if not animations:
            raise self.fail("the GLB has no animation")
        anim = animations[0]
        samplers = anim.samplers or []
        times, tracks = [], {}
        for channel in anim.channels or []:
            target = channel.target
            path = getattr(target, "path", None)
            if target is None or target.node not in index or path not in ("rotation",
                                                                            "translation"):
                continue
            if not isinstance(channel.sampler, int) or not 0 <= channel.sampler < len(samplers):
                raise self.fail(f"animation channel points at missing sampler {channel.sampler}")
            sampler = samplers[channel.sampler]
            t = self.accessor(sampler.input, "SCALAR")[:, 0]
            values = self.accessor(sampler.output, "VEC4" if path == "rotation" else "VEC3")
            mode = sampler.interpolation or "LINEAR"
            per_key = 3 if mode == "CUBICSPLINE" else 1
            if mode not in ("LINEAR", "STEP", "CUBICSPLINE"):
                raise self.fail(f"animation sampler has unknown interpolation {mode!r}")
            if len(t) == 0 or len(values) != per_key * len(t):
                raise self.fail(f"animation sampler {channel.sampler}: {len(t)} key times but "
                                f"{len(values)} values")
            if np.any(np.diff(t) <= 0):
                raise self.fail(f"animation sampler {channel.sampler}: key times do not increase")
            if per_key == 3:  # keep the values, drop the tangents
                values = values[1::3]
            if path == "rotation":
                norms = np.linalg.norm(values, axis=1)
                if np.any(norms < 1e-8):
                    raise self.fail(f"animation sampler {channel.sampler}: zero quaternion")
                values = values / norms[:, None]
            times.append(t)
            tracks[(index[target.node], path)] = (t, values, mode == "STEP")
        if not tracks:
            raise self.fail("the GLB's animation moves none of the skin's joints")
        return times, tracks

    def frame_rate(self, times: list[np.ndarray]) -> float:
        stored = None
        extras = self.gltf.animations[0].extras
        if isinstance(extras, dict) and isinstance(extras.get(EXTRAS_KEY), dict):
            stored = extras[EXTRAS_KEY].get("fps")
        if isinstance(stored, (int, float)) and 0 < stored <= 1000:
            return float(stored)
        steps = np.concatenate([np.diff(t) for t in times])
        if len(steps) == 0:
            return 30.0  # a single pose: any rate describes it
        fps = 1.0 / float(np.median(steps))
        return float(round(fps)) if abs(fps - round(fps)) < 0.01 * fps else fps

    def frame_grid(self, times: list[np.ndarray], fps: float, num_joints: int) -> np.ndarray:
        start = min(float(t[0]) for t in times)
        stop = max(float(t[-1]) for t in times)
        # float32 key times: a last key a hair before its frame still counts as that frame
        frames = int(np.floor((stop - start) * fps + 1e-3)) + 1
        if frames > MAX_FRAMES or frames * num_joints > MAX_FRAME_VALUES:
            raise self.fail(f"animation of {stop - start:.1f} s at {fps:g} fps is too long")
        return start + np.arange(frames) / fps

    def sample(self, track, grid: np.ndarray, rest: np.ndarray,
               rotation: bool = False) -> np.ndarray:
        """A track at the grid times (held before its first and after its last key)."""
        if track is None:
            return np.broadcast_to(rest, (len(grid), len(rest)))
        t, values, step = track
        if len(t) == 1:
            return np.broadcast_to(values[0], (len(grid), len(rest)))
        at = np.clip(grid, t[0], t[-1])
        if step:
            return values[np.searchsorted(t, at, side="right") - 1]
        if rotation:
            return Slerp(t, Rotation.from_quat(values))(at).as_quat()
        return np.stack([np.interp(at, t, values[:, c]) for c in range(values.shape[1])], 1)
