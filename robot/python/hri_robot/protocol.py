"""The robot protocol's two messages (docs/robot-protocol.md), in Python.

The actor sends a *command*: a query on ``hri/v1/site/{site}/robot/{robot}/io/act``
whose payload is UTF-8 JSON. The driver answers with a *frame bundle*:

    b"HRIF" | u32 little-endian header length | JSON header | gray planes | depth planes

The planes are raw, row-major: all 8 gray frames (oldest first), then all 8
depth frames, each at the camera's own size. Nothing here needs more than
the standard library and numpy.
"""

import json
import struct
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

PROTOCOL_VERSION = 1
BUNDLE_MAGIC = b"HRIF"
FRAMES_PER_STEP = 8
ACTIONS = ("W", "LTH", "H", "HS")

# numpy dtype of each depth encoding (gray is always gray8 = uint8).
DEPTH_ENCODINGS = {"depth8": np.uint8, "depth16_mm": np.dtype("<u2"), "depth32f_m": np.dtype("<f4")}


def act_key(site: str, robot: str) -> str:
    """The key a driver declares its queryable on."""
    return f"hri/v1/site/{site}/robot/{robot}/io/act"


class ProtocolError(ValueError):
    """A command this driver cannot take (it answers with an error reply)."""


@dataclass(frozen=True)
class Command:
    step_id: int
    attempt: int
    command: str  # "observe" or "act"
    action: Optional[str]  # W, LTH, H, HS with "act"
    frames: int
    episode: int
    index: int
    policy_version: int
    greedy: bool
    # Why the command is sent again: None the first time, else "refused",
    # "error" or "unanswered" (after which a reply already sent may be sent again).
    retry: Optional[str] = None
    # A random id of the actor's run: step ids are unique within it.
    run_id: int = 0

    @staticmethod
    def parse(payload: bytes) -> "Command":
        try:
            d = json.loads(payload.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise ProtocolError(f"the command is not JSON: {e}") from e
        if not isinstance(d, dict) or d.get("v") != PROTOCOL_VERSION:
            raise ProtocolError(f"protocol version {d.get('v') if isinstance(d, dict) else None}, "
                                f"this driver speaks {PROTOCOL_VERSION}")
        kind = d.get("command")
        action = d.get("action")
        if kind not in ("observe", "act"):
            raise ProtocolError(f"unknown command {kind!r}")
        if kind == "act" and action not in ACTIONS:
            raise ProtocolError(f"unknown action {action!r}: one of {', '.join(ACTIONS)}")
        frames = d.get("frames", FRAMES_PER_STEP)
        if frames != FRAMES_PER_STEP:
            raise ProtocolError(f"{frames} frames asked for, the protocol has {FRAMES_PER_STEP}")
        return Command(
            step_id=int(d["step_id"]),
            attempt=int(d.get("attempt", 1)),
            command=kind,
            action=action if kind == "act" else None,
            frames=frames,
            episode=int(d.get("episode", 0)),
            index=int(d.get("index", 0)),
            policy_version=int(d.get("policy_version", 0)),
            greedy=bool(d.get("greedy", False)),
            retry=d.get("retry"),
            run_id=int(d.get("run_id", 0)),
        )


@dataclass
class Capture:
    """A step's frames at the camera's size: ``gray`` uint8 [8, h, w]; ``depth``
    [8, h', w'] of the encoding's dtype; each pair's capture time in ms."""

    gray: np.ndarray
    depth: np.ndarray
    depth_encoding: str = "depth8"
    frame_ms: List[float] = field(default_factory=list)


def encode_bundle(
    command: Command,
    capture: Capture,
    *,
    handshake: Optional[bool] = None,
    touch: Optional[float] = None,
    events: Optional[dict] = None,
    boot_id: Optional[str] = None,
    episode_over: bool = False,
) -> bytes:
    """The reply to ``command``: header and planes."""
    gray, depth = capture.gray, capture.depth
    dtype = DEPTH_ENCODINGS[capture.depth_encoding]
    if gray.dtype != np.uint8 or gray.ndim != 3 or depth.ndim != 3:
        raise ValueError("gray must be uint8 [frames, h, w] and depth [frames, h, w]")
    header = {
        "v": PROTOCOL_VERSION,
        "step_id": command.step_id,
        "command": command.command,
        "gray": {"width": gray.shape[2], "height": gray.shape[1], "frames": gray.shape[0], "encoding": "gray8"},
        "depth": {
            "width": depth.shape[2],
            "height": depth.shape[1],
            "frames": depth.shape[0],
            "encoding": capture.depth_encoding,
        },
        "frame_ms": list(capture.frame_ms),
    }
    if handshake is not None:
        header["handshake"] = bool(handshake)
    if touch is not None:
        header["touch"] = float(touch)
    if events is not None:
        header["events"] = {"eye_contact": bool(events["eye_contact"]), "smile": bool(events["smile"])}
    if boot_id is not None:
        header["boot_id"] = boot_id
    if episode_over:
        header["episode_over"] = True
    text = json.dumps(header).encode("utf-8")
    body = np.ascontiguousarray(gray).tobytes() + np.ascontiguousarray(depth.astype(dtype, copy=False)).tobytes()
    return BUNDLE_MAGIC + struct.pack("<I", len(text)) + text + body


def error_reply(step_id: Optional[int], error: str) -> bytes:
    """The payload of a ``reply_err``: the driver could not do the step."""
    return json.dumps({"step_id": step_id, "error": error}).encode("utf-8")


def decode_bundle(data: bytes):
    """(header, gray, depth) of a bundle; for tests and tools."""
    if data[:4] != BUNDLE_MAGIC:
        raise ValueError("not a frame bundle")
    (n,) = struct.unpack("<I", data[4:8])
    header = json.loads(data[8 : 8 + n].decode("utf-8"))
    body = data[8 + n :]
    g, d = header["gray"], header["depth"]
    glen = g["frames"] * g["height"] * g["width"]
    gray = np.frombuffer(body[:glen], np.uint8).reshape(g["frames"], g["height"], g["width"])
    depth = np.frombuffer(body[glen:], DEPTH_ENCODINGS[d["encoding"]]).reshape(d["frames"], d["height"], d["width"])
    return header, gray, depth
