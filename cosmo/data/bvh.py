"""BVH reader, vectorised over frames.

Handles what real files contain: any rotation order per joint, position
channels on any joint (a joint's position channels give its local
translation, replacing OFFSET, the common reading and the one the Bandai Namco
files follow: their per-joint positions equal their offsets), End Sites,
CRLF line ends, tabs, and rejects with a clear `BVHParseError` a frame count
that disagrees with the data, unknown channel names, unbalanced braces, and
non-finite values.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from cosmo.data.errors import BVHParseError
from cosmo.data.motion import SourceMotion
from cosmo.data.rotations import quat_from_euler

VALID_CHANNELS = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")


class _Joint:
    __slots__ = ("name", "parent", "offset", "channels", "end_site")

    def __init__(self, name: str, parent: int):
        self.name = name
        self.parent = parent
        self.offset: np.ndarray | None = None
        self.channels: list[str] = []
        self.end_site: np.ndarray | None = None


def _parse_floats(tokens: list[str], what: str, path: str) -> np.ndarray:
    try:
        values = np.array([float(t) for t in tokens])
    except ValueError as exc:
        raise BVHParseError(f"{path}: {what} must be numbers, got {tokens}") from exc
    if not np.all(np.isfinite(values)):
        raise BVHParseError(f"{path}: {what} contains non-finite values: {tokens}")
    return values


class _HierarchyParser:
    """The HIERARCHY section's tokens, read one keyword at a time (a handler per keyword)."""

    def __init__(self, text: str, path: str):
        self.tokens, self.path = text.split(), path
        self.joints: list[_Joint] = []
        self.stack: list[int | str] = []  # joint index, or "end" for an End Site block
        self.pending: _Joint | str | None = None
        self.i = 1

    def error(self, message: str) -> BVHParseError:
        return BVHParseError(f"{self.path}: {message}")

    def parse(self) -> list[_Joint]:
        tokens = self.tokens
        if not tokens or tokens[0] != "HIERARCHY":
            raise self.error("file must start with HIERARCHY")
        handlers = {"ROOT": self.joint, "JOINT": self.joint, "End": self.end_site, "{": self.open, "}": self.close,
                    "OFFSET": self.offset, "CHANNELS": self.channels}
        while self.i < len(tokens):
            tok = tokens[self.i]
            if tok not in handlers:
                raise self.error(f"unexpected token {tok!r} in HIERARCHY")
            handlers[tok](tok)
        if self.stack:
            raise self.error(f"HIERARCHY ends with {len(self.stack)} unclosed '{{'")
        if not self.joints:
            raise self.error("HIERARCHY defines no joints")
        return self.joints

    def joint(self, tok: str) -> None:
        tokens, i, stack = self.tokens, self.i, self.stack
        if i + 1 >= len(tokens):
            raise self.error(f"{tok} without a name")
        name = tokens[i + 1]
        if tok == "ROOT" and (self.joints or stack):
            raise self.error(f"only one ROOT is supported (second ROOT {name!r})")
        if tok == "JOINT" and not stack:
            raise self.error(f"JOINT {name!r} outside any ROOT")
        if stack and stack[-1] == "end":
            raise self.error(f"JOINT {name!r} inside an End Site")
        if any(j.name == name for j in self.joints):
            raise self.error(f"joint name {name!r} appears twice")
        self.pending = _Joint(name, int(stack[-1]) if stack else -1)
        self.i += 2

    def end_site(self, _: str) -> None:
        if self.i + 1 >= len(self.tokens) or self.tokens[self.i + 1] != "Site":
            raise self.error("'End' must be followed by 'Site'")
        if not self.stack or self.stack[-1] == "end":
            raise self.error("End Site outside a joint")
        self.pending = "end"
        self.i += 2

    def open(self, _: str) -> None:
        if self.pending is None:
            raise self.error(f"'{{' without a ROOT/JOINT/End Site before it (token {self.i})")
        if self.pending == "end":
            self.stack.append("end")
        else:
            self.joints.append(self.pending)
            self.stack.append(len(self.joints) - 1)
        self.pending = None
        self.i += 1

    def close(self, _: str) -> None:
        if not self.stack:
            raise self.error("unbalanced '}' in HIERARCHY")
        top = self.stack.pop()
        if top != "end" and self.joints[int(top)].offset is None:
            raise self.error(f"joint {self.joints[int(top)].name!r} has no OFFSET")
        self.i += 1

    def offset(self, _: str) -> None:
        if not self.stack:
            raise self.error("OFFSET outside a joint")
        offset = _parse_floats(self.tokens[self.i + 1 : self.i + 4], "OFFSET", self.path)
        if offset.shape != (3,):
            raise self.error("OFFSET needs 3 numbers")
        if self.stack[-1] == "end":
            self.joints[int(self.stack[-2])].end_site = offset
        else:
            self.joints[int(self.stack[-1])].offset = offset
        self.i += 4

    def channels(self, _: str) -> None:
        if not self.stack or self.stack[-1] == "end":
            raise self.error("CHANNELS outside a joint")
        joint, tokens, i = self.joints[int(self.stack[-1])], self.tokens, self.i
        try:
            count = int(tokens[i + 1])
        except (IndexError, ValueError) as exc:
            raise self.error(f"CHANNELS of {joint.name!r} needs a count") from exc
        names = tokens[i + 2 : i + 2 + count]
        bad = [c for c in names if c not in VALID_CHANNELS]
        if len(names) != count or bad:
            raise self.error(f"joint {joint.name!r} declares {count} channels but lists {names}; valid channel names are {list(VALID_CHANNELS)}")
        if len(set(names)) != len(names):
            raise self.error(f"joint {joint.name!r} repeats a channel: {names}")
        joint.channels = names
        self.i += 2 + count


def _parse_hierarchy(text: str, path: str) -> list[_Joint]:
    return _HierarchyParser(text, path).parse()


_HEADER = re.compile(r"^\s*Frames:\s*(\S+)\s*\r?\n\s*Frame Time:\s*(\S+)\s*\r?\n", re.MULTILINE)


def parse_bvh(text: str, path: str = "<string>") -> SourceMotion:
    """Parse BVH text into a SourceMotion (source units and axes)."""
    parts = re.split(r"^\s*MOTION\s*$", text, maxsplit=1, flags=re.MULTILINE)
    if len(parts) != 2:
        raise BVHParseError(f"{path}: no MOTION section")
    joints = _parse_hierarchy(parts[0], path)
    header = _HEADER.match(parts[1].lstrip("\r\n"))
    body_text = parts[1].lstrip("\r\n")
    if header is None:
        raise BVHParseError(f"{path}: MOTION must be followed by 'Frames: N' and 'Frame Time: dt' lines")
    try:
        n_frames = int(header.group(1))
        frame_time = float(header.group(2))
    except ValueError as exc:
        raise BVHParseError(f"{path}: bad Frames/Frame Time values {header.groups()}") from exc
    if n_frames < 1:
        raise BVHParseError(f"{path}: Frames must be at least 1, got {n_frames}")
    if not (np.isfinite(frame_time) and frame_time > 0):
        raise BVHParseError(f"{path}: Frame Time must be positive, got {frame_time}")

    n_channels = sum(len(j.channels) for j in joints)
    data_text = body_text[header.end():]
    n_lines = len(re.findall(r"(?m)^[ \t]*[^\s]", data_text))
    if n_lines != n_frames:
        raise BVHParseError(
            f"{path}: header says Frames: {n_frames} but the motion block has {n_lines} data lines"
        )
    try:
        values = np.array(data_text.split(), dtype=np.float64)
    except ValueError as exc:
        raise BVHParseError(f"{path}: motion data contains a non-numeric value ({exc})") from exc
    # per line, not in total: a line with a value too many and another with one too few add up
    counts = [len(line.split()) for line in data_text.splitlines() if line.strip()]
    if values.size != n_frames * n_channels or any(c != n_channels for c in counts):
        bad = next(k for k, c in enumerate(counts) if c != n_channels)
        raise BVHParseError(
            f"{path}: each frame needs {n_channels} values (the HIERARCHY's channels), "
            f"but data line {bad + 1} has {counts[bad]}"
        )
    if not np.all(np.isfinite(values)):
        frame = int(np.flatnonzero(~np.isfinite(values))[0] // max(n_channels, 1))
        raise BVHParseError(f"{path}: motion data has NaN/inf values (first in frame {frame})")
    frames = values.reshape(n_frames, n_channels)
    return _assemble(joints, frames, frame_time, path)


def _assemble(joints: list[_Joint], frames: np.ndarray, frame_time: float, path: str) -> SourceMotion:
    n_frames = frames.shape[0]
    n_joints = len(joints)
    offsets = np.stack([j.offset for j in joints])
    local_pos = np.broadcast_to(offsets, (n_frames, n_joints, 3)).copy()
    euler = np.zeros((n_frames, n_joints, 3))
    orders: list[str] = []
    base = 0
    for k, joint in enumerate(joints):
        rot_axes = []
        for c, name in enumerate(joint.channels):
            axis = "XYZ".index(name[0])
            if name.endswith("position"):
                local_pos[:, k, axis] = frames[:, base + c]
            else:
                euler[:, k, len(rot_axes)] = frames[:, base + c]
                rot_axes.append(name[0])
        # Joints with fewer than 3 rotation channels: remaining axes at angle 0.
        order = "".join(rot_axes) + "".join(a for a in "XYZ" if a not in rot_axes)
        orders.append(order)
        base += len(joint.channels)
    local_quat = np.empty((n_frames, n_joints, 4))
    for order in sorted(set(orders)):
        idx = [k for k, o in enumerate(orders) if o == order]
        local_quat[:, idx] = quat_from_euler(order, euler[:, idx], degrees=True)
    return SourceMotion(
        joint_names=tuple(j.name for j in joints),
        parents=np.array([j.parent for j in joints], dtype=np.int64),
        local_quat_wxyz=local_quat,
        local_pos=local_pos,
        frame_time_s=frame_time,
        source_path=path,
        end_sites={k: j.end_site for k, j in enumerate(joints) if j.end_site is not None},
    )


def read_bvh(path: str | Path) -> SourceMotion:
    """Read a BVH file (any line ends, any encoding that is ASCII-compatible)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"BVH file not found: {path}")
    text = path.read_text(encoding="utf-8", errors="replace")
    return parse_bvh(text, str(path))
