"""CMU ASF (skeleton) + AMC (motion) reader.

The ASF `:units` section gives the length unit (`length L`: one file unit is
1/L inches, so metres per unit = 0.0254 / L) and whether angles are in
degrees or radians. Each bone b has a rest direction d_b and length l_b in the
world frame and an `axis` orientation C_b (Euler angles applied in the listed
order about fixed axes). With M_b the AMC rotation (the bone's dofs, same
convention), its local rotation is L_b = C_b M_b C_b^-1, its global rotation
G_b = G_parent L_b, and it spans from the parent's end to
end_b = end_parent + G_b d_b l_b.

We return it as a joint tree like BVH: joint b sits at the *start* of bone b
(as the CMU BVH conversion places LeftUpLeg at the start of lfemur), so its
offset from its parent's joint is the parent's bone vector d_p l_p, and a leaf
bone's own vector becomes its End Site.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from cosmo.data.errors import AsfAmcParseError
from cosmo.data.motion import SourceMotion
from cosmo.data.rotations import quat_mul

_ROT_DOFS = ("rx", "ry", "rz")
_AXIS_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
_ALL_DOFS = ("tx", "ty", "tz", "rx", "ry", "rz")


@dataclass
class _Bone:
    name: str
    direction: np.ndarray = field(default_factory=lambda: np.zeros(3))
    length: float = 0.0
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axis_order: str = "XYZ"
    dofs: tuple[str, ...] = ()


@dataclass
class AsfSkeleton:
    """A parsed ASF file."""

    bones: dict[str, _Bone]
    children: dict[str, list[str]]
    root_order: tuple[str, ...]
    root_axis_order: str
    root_orientation: np.ndarray
    length_unit_m: float
    degrees: bool
    path: str

    def order(self) -> list[str]:
        """Bones in topological order, root first (breadth-first over the hierarchy)."""
        out, queue = [], ["root"]
        while queue:
            b = queue.pop(0)
            out.append(b)
            queue.extend(self.children.get(b, []))
        return out


def _floats(tokens: list[str], what: str, path: str, n: int | None = None) -> np.ndarray:
    """`tokens` as finite floats (exactly `n` of them when given); a named error otherwise."""
    if n is not None and len(tokens) != n:
        raise AsfAmcParseError(f"{path}: {what} needs {n} number(s), got {tokens} (is the file cut?)")
    try:
        values = np.array([float(t) for t in tokens])
    except ValueError as exc:
        raise AsfAmcParseError(f"{path}: {what} must be numbers, got {tokens}") from exc
    if not np.all(np.isfinite(values)):
        raise AsfAmcParseError(f"{path}: {what} has non-finite values: {tokens}")
    return values


def _sections(text: str) -> dict[str, list[str]]:
    sections: dict[str, list[str]] = {}
    current = None
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if line.startswith(":"):
            head, _, rest = line[1:].partition(" ")
            current = head.lower()
            sections[current] = [rest.strip()] if rest.strip() else []
        elif current is not None:
            sections[current].append(line)
    return sections


def parse_asf(text: str, path: str = "<string>") -> AsfSkeleton:
    sec = _sections(text)
    for need in ("units", "root", "bonedata", "hierarchy"):
        if need not in sec:
            raise AsfAmcParseError(f"{path}: ASF lacks the :{need} section")
    unit_m, degrees = _units(sec["units"], path)
    root_order, root_axis, root_orient = _root(sec["root"], path)
    bones = _bonedata(sec["bonedata"], path)
    children = _hierarchy(sec["hierarchy"], bones, path)
    skel = AsfSkeleton(bones, children, root_order, root_axis, root_orient, unit_m, degrees, path)
    if len(skel.order()) != len(bones):
        orphan = sorted(set(bones) - set(skel.order()))
        raise AsfAmcParseError(f"{path}: bones not reachable from root in :hierarchy: {orphan}")
    return skel


def _units(lines: list[str], path: str) -> tuple[float, bool]:
    """Metres per length unit and whether angles are degrees, from :units."""
    units = dict(line.split(None, 1) for line in lines if len(line.split()) >= 2)
    if "length" not in units:
        raise AsfAmcParseError(f"{path}: :units has no 'length' entry")
    length = float(_floats([units["length"]], ":units length", path)[0])
    if length <= 0:
        raise AsfAmcParseError(f"{path}: :units length must be positive, got {length}")
    angle = units.get("angle", "deg").strip().lower()  # ASF default is degrees
    if angle not in ("deg", "rad"):
        raise AsfAmcParseError(f"{path}: :units angle must be 'deg' or 'rad', got {angle!r}")
    return 0.0254 / length, angle == "deg"


def _root(lines: list[str], path: str) -> tuple[tuple[str, ...], str, np.ndarray]:
    """The root's dof order, axis order and orientation, from :root."""
    root = {line.split()[0].lower(): line.split()[1:] for line in lines}
    root_order = tuple(t.lower() for t in root.get("order", ["TX", "TY", "TZ", "RX", "RY", "RZ"]))
    bad = [d for d in root_order if d not in _ALL_DOFS]
    if bad:
        raise AsfAmcParseError(f"{path}: :root order has unknown dof(s) {bad}; valid: {list(_ALL_DOFS)}")
    axis = root.get("axis", ["XYZ"])
    if len(axis) != 1 or axis[0].upper() not in _AXIS_ORDERS:
        raise AsfAmcParseError(f"{path}: :root axis must be one of {list(_AXIS_ORDERS)}, got {axis}")
    return root_order, axis[0].upper(), _floats(root.get("orientation", ["0", "0", "0"]), ":root orientation", path, 3)


def _bonedata(lines: list[str], path: str) -> dict[str, _Bone]:
    """The bones of :bonedata (and the root), each from its begin ... end block."""
    bones: dict[str, _Bone] = {"root": _Bone("root")}
    current: _Bone | None = None
    for line in lines:
        tok = line.split()
        key = tok[0].lower()
        if key == "begin":
            current = _Bone("")
        elif key == "end":
            if current is None or not current.name:
                raise AsfAmcParseError(f"{path}: a :bonedata block has no name")
            bones[current.name] = current
            current = None
        elif current is None:
            raise AsfAmcParseError(f"{path}: {line!r} outside a begin/end bone block")
        else:
            _bone_line(current, key, tok, path)
    if current is not None:
        raise AsfAmcParseError(f"{path}: :bonedata ends inside a bone block")
    return bones


def _bone_line(bone: _Bone, key: str, tok: list[str], path: str) -> None:
    if key in ("name", "direction", "length", "axis", "dof") and len(tok) < 2:
        raise AsfAmcParseError(f"{path}: bone {bone.name or '(unnamed)'!r}: {key!r} has no value (is the file cut?)")
    if key == "name":
        bone.name = tok[1]
    elif key == "direction":
        bone.direction = _floats(tok[1:4], f"direction of {bone.name}", path, 3)
    elif key == "length":
        bone.length = float(_floats(tok[1:2], f"length of {bone.name}", path, 1)[0])
    elif key == "axis":
        bone.axis = _floats(tok[1:4], f"axis of {bone.name}", path, 3)
        bone.axis_order = tok[4].upper() if len(tok) > 4 else "XYZ"
        if bone.axis_order not in _AXIS_ORDERS:
            raise AsfAmcParseError(f"{path}: bone {bone.name!r}: axis order {tok[4]!r} is not one of {list(_AXIS_ORDERS)}")
    elif key == "dof":
        dofs = tuple(t.lower() for t in tok[1:])
        bad = [d for d in dofs if d not in _ROT_DOFS]
        if bad:
            raise AsfAmcParseError(f"{path}: bone {bone.name!r} has unsupported dof(s) {bad}; supported: {list(_ROT_DOFS)}")
        bone.dofs = dofs


def _hierarchy(lines: list[str], bones: dict[str, _Bone], path: str) -> dict[str, list[str]]:
    """Children per bone, from :hierarchy, which must open with `begin` and close with `end` (a
    file cut inside it would otherwise read as a smaller skeleton)."""
    keys = [line.split()[0].lower() for line in lines]
    if keys[:1] != ["begin"] or keys[-1:] != ["end"] or keys.count("begin") != 1 or keys.count("end") != 1:
        raise AsfAmcParseError(f"{path}: :hierarchy must be one 'begin' ... 'end' block (is the file cut?)")
    children: dict[str, list[str]] = {}
    for line in lines[1:-1]:
        tok = line.split()
        for name in tok:
            if name not in bones:
                raise AsfAmcParseError(f"{path}: :hierarchy names unknown bone {name!r}; bones: {list(bones)}")
        children.setdefault(tok[0], []).extend(tok[1:])
    return children


def parse_amc(text: str, skel: AsfSkeleton, path: str = "<string>") -> dict[str, np.ndarray]:
    """Per bone, a (T, n_dof) array of AMC values (in file order of the dofs)."""
    lines = [ln.strip() for ln in text.splitlines()]
    lines = [ln for ln in lines if ln and not ln.startswith(("#", ":"))]
    first = [ln.split(None, 1)[0] for ln in lines]
    is_frame = np.array([f.isdigit() for f in first])
    starts = np.flatnonzero(is_frame)
    if starts.size == 0:
        raise AsfAmcParseError(f"{path}: AMC has no frames")
    if starts[0] != 0:
        raise AsfAmcParseError(f"{path}: AMC data before the first frame number: {lines[0]!r}")
    numbers = np.array([int(first[s]) for s in starts])
    if np.any(np.diff(numbers) != 1):
        k = int(np.flatnonzero(np.diff(numbers) != 1)[0])
        raise AsfAmcParseError(f"{path}: AMC frame numbers jump from {numbers[k]} to {numbers[k + 1]}")
    per_frame = np.diff(np.append(starts, len(lines))) - 1
    n_frames = len(starts)
    layout = first[1 : starts[1] if n_frames > 1 else len(lines)]
    if np.any(per_frame != len(layout)):
        k = int(np.flatnonzero(per_frame != len(layout))[0])
        raise AsfAmcParseError(
            f"{path}: AMC frame {numbers[k]} lists {per_frame[k]} bones, frame {numbers[0]} lists {len(layout)}"
        )
    names = np.array(first, dtype=object)[~is_frame].reshape(n_frames, len(layout))
    if np.any(names != np.array(layout, dtype=object)[None]):
        k = int(np.flatnonzero(np.any(names != np.array(layout, dtype=object)[None], axis=1))[0])
        raise AsfAmcParseError(f"{path}: AMC frame {numbers[k]} lists bones in a different order than frame {numbers[0]}")
    unknown = [b for b in layout if b not in skel.bones]
    if unknown:
        raise AsfAmcParseError(f"{path}: AMC names bones the ASF lacks: {unknown}")
    widths = [len(skel.root_order) if b == "root" else len(skel.bones[b].dofs) for b in layout]
    body = [ln.split(None, 1)[1] if " " in ln or "\t" in ln else "" for ln, f in zip(lines, is_frame) if not f]
    try:
        values = np.array(" ".join(body).split(), dtype=np.float64)
    except ValueError as exc:
        raise AsfAmcParseError(f"{path}: AMC has a non-numeric value ({exc})") from exc
    if values.size != n_frames * sum(widths):
        raise AsfAmcParseError(
            f"{path}: AMC values do not match the ASF dofs: expected {sum(widths)} per frame "
            f"({dict(zip(layout, widths))}), got {values.size / n_frames:.2f} on average"
        )
    if not np.all(np.isfinite(values)):
        raise AsfAmcParseError(f"{path}: AMC has NaN/inf values")
    table = values.reshape(n_frames, sum(widths))
    cols = np.cumsum([0] + widths)
    return {b: table[:, cols[k] : cols[k + 1]] for k, b in enumerate(layout)}


def _rot(order: str, angles: np.ndarray, degrees: bool) -> Rotation:
    """Rotation applying `angles` about fixed axes in `order` (ASF convention)."""
    return Rotation.from_euler(order.lower(), angles, degrees=degrees)


def to_source_motion(skel: AsfSkeleton, amc: dict[str, np.ndarray], frame_time_s: float, path: str) -> SourceMotion:
    order = skel.order()
    index = {b: i for i, b in enumerate(order)}
    parent_of = {c: p for p, cs in skel.children.items() for c in cs}
    n_frames = next(iter(amc.values())).shape[0]
    n = len(order)
    local_quat = np.zeros((n_frames, n, 4))
    local_quat[..., 0] = 1.0
    local_pos = np.zeros((n_frames, n, 3))
    end_sites: dict[int, np.ndarray] = {}

    root_vals = amc.get("root", np.zeros((n_frames, len(skel.root_order))))
    rot_dofs = [d for d in skel.root_order if d.startswith("r")]
    rot_vals = np.stack([root_vals[:, skel.root_order.index(d)] for d in rot_dofs], axis=1)
    c_root = _rot(skel.root_axis_order, skel.root_orientation, skel.degrees)
    m_root = _rot("".join(d[1] for d in rot_dofs), rot_vals, skel.degrees)
    local_quat[:, 0] = (c_root * m_root * c_root.inv()).as_quat(scalar_first=True)
    for k, axis in enumerate("xyz"):
        if f"t{axis}" in skel.root_order:
            local_pos[:, 0, k] = root_vals[:, skel.root_order.index(f"t{axis}")]

    for b in order[1:]:
        bone = skel.bones[b]
        j = index[b]
        parent = skel.bones[parent_of[b]]
        local_pos[:, j] = parent.direction * parent.length
        if b not in skel.children:
            end_sites[j] = bone.direction * bone.length
        if not bone.dofs:
            continue
        if b not in amc:
            raise AsfAmcParseError(f"{path}: AMC has no values for bone {b!r}, which has dofs {bone.dofs}")
        c = _rot(bone.axis_order, bone.axis, skel.degrees)
        m = _rot("".join(d[1] for d in bone.dofs), amc[b], skel.degrees)
        # Express C M C^-1 as quaternions, batched over frames.
        cq = np.broadcast_to(c.as_quat(scalar_first=True), (n_frames, 4))
        local_quat[:, j] = quat_mul(quat_mul(cq, m.as_quat(scalar_first=True)), c.inv().as_quat(scalar_first=True))
    return SourceMotion(
        joint_names=tuple(order),
        parents=np.array([-1] + [index[parent_of[b]] for b in order[1:]], dtype=np.int64),
        local_quat_wxyz=local_quat,
        local_pos=local_pos,
        frame_time_s=frame_time_s,
        source_path=path,
        unit_m=skel.length_unit_m,
        end_sites=end_sites,
    )


#: CMU's AMC files are captured at 120 Hz and do not say so in the file.
CMU_AMC_FPS = 120.0


def find_asf(amc_path: Path) -> Path:
    """The ASF for an AMC: same stem, else the subject prefix (`01_01.amc` -> `01.asf`)."""
    candidates = [amc_path.with_suffix(".asf"), amc_path.with_name(re.split(r"_", amc_path.stem)[0] + ".asf")]
    for c in candidates:
        if c.is_file():
            return c
    raise FileNotFoundError(f"no ASF skeleton found for {amc_path}; looked for {[str(c) for c in candidates]}")


def read_asf_amc(amc_path: str | Path, asf_path: str | Path | None = None, fps: float = CMU_AMC_FPS) -> SourceMotion:
    """Read an AMC motion with its ASF skeleton (found beside it when not given)."""
    amc_path = Path(amc_path)
    if not amc_path.is_file():
        raise FileNotFoundError(f"AMC file not found: {amc_path}")
    asf_path = Path(asf_path) if asf_path is not None else find_asf(amc_path)
    if not asf_path.is_file():
        raise FileNotFoundError(f"ASF file not found: {asf_path}")
    skel = parse_asf(asf_path.read_text(errors="replace"), str(asf_path))
    amc = parse_amc(amc_path.read_text(errors="replace"), skel, str(amc_path))
    if not (fps > 0):
        raise AsfAmcParseError(f"{amc_path}: fps must be positive, got {fps}")
    return to_source_motion(skel, amc, 1.0 / fps, str(amc_path))
