"""A fake robot, so the whole chain runs without one: its camera serves
frames from a recorded dataset folder (the fleet's own format, PNGs and a
CSV: docs/dataset-format.md) or from photographs, and its hand reports
touches by a rule. Motions and speech are logged, and take ``act_seconds``.

With a dataset, the fake robot walks through the recording: ``observe``
serves a row's state, each ``act`` the next row's state, with the events
that followed the previous row's recorded action (dataset rows hold e(t+1)),
so the actor sees what the recorded place showed. Frames are scaled up to
the camera's size (320x240, as Pepper's QVGA) and depth is sent as 16-bit
millimetres, so the actor's resizing and depth conversion are exercised.
"""

import csv
import logging
import os
import random
import time
from dataclasses import replace
from typing import List, Optional, Sequence

import cv2
import numpy as np

from .protocol import DEPTH_ENCODINGS, Capture, Command, decode_bundle, encode_bundle
from .robot import MotionService, Robot, SpeechService, TouchService, VideoService

log = logging.getLogger("hri_robot.fake")

CAMERA = (320, 240)  # width, height: Pepper's kQVGA
NEAR_MM, FAR_MM = 400.0, 3680.0  # Pepper's 8-bit depth range (docs/robot-protocol.md)


class DatasetFrames:
    """A recorded dataset's states and events, in row order, looping.

    Every transition it serves is one the recording holds: ``act`` at row
    k serves row k's events (which followed row k's action) and row k+1's
    state, as long as row k+1 continues row k's episode. Where the recorded
    episode ends (a terminal row, a gap in the step numbers, the last row),
    there is no recorded next state: ``act`` says the episode is over
    (``episode_over``), and the next ``observe`` starts at the next recorded
    episode's first row."""

    def __init__(self, folder: str):
        self.folder = folder
        path = os.path.join(folder, "steps.csv")
        if not os.path.exists(os.path.join(folder, "manifest.json")):
            raise FileNotFoundError(f"{folder} is no finished dataset (no manifest.json)")
        with open(path, newline="") as f:
            self.rows = list(csv.DictReader(f))
        if not self.rows:
            raise ValueError(f"{path} has no steps")
        self.cursor = 0
        self.over = False

    def _ends_episode(self, k: int) -> bool:
        row = self.rows[k]
        if row["terminal"] == "1" or k + 1 == len(self.rows):
            return True
        nxt = self.rows[k + 1]
        return nxt["episode"] != row["episode"] or int(nxt["step"]) != int(row["step"]) + 1

    def _frames(self, row: dict, modality: str) -> np.ndarray:
        ep, step = int(row["episode"]), int(row["step"])
        frames = []
        for i in range(8):
            p = os.path.join(self.folder, "frames", f"ep{ep:04}", f"{modality}_{step:06}_{i}.png")
            img = cv2.imread(p, cv2.IMREAD_GRAYSCALE)
            if img is None:
                raise FileNotFoundError(p)
            frames.append(img)
        return np.stack(frames)

    def _state(self, k: int):
        row = self.rows[k]
        return self._frames(row, "gray"), self._frames(row, "depth")

    def observe(self):
        """The current row's state (after an episode's end: the next episode's first)."""
        if self.over:
            self.cursor = (self.cursor + 1) % len(self.rows)
            self.over = False
        gray, depth = self._state(self.cursor)
        return gray, depth, None

    def act(self):
        """The current row's recorded events and the next row's state; at
        the end of a recorded episode, the current state again, and the
        episode is over."""
        row = self.rows[self.cursor]
        events = {"handshake": row["handshake"] == "1", "eye_contact": row["eye_contact"] == "1",
                  "smile": row["smile"] == "1"}
        if self._ends_episode(self.cursor):
            self.over = True
        else:
            self.cursor += 1
        gray, depth = self._state(self.cursor)
        return gray, depth, events

    def episode_over(self) -> bool:
        return self.over


def fit(photo: np.ndarray) -> np.ndarray:
    """A photo in the camera's frame: scaled to fit, its shape kept, the
    rest filled with its mean (a squashed face is no face to a cascade)."""
    w, h = CAMERA
    k = min(w / photo.shape[1], h / photo.shape[0])
    size = (max(1, round(photo.shape[1] * k)), max(1, round(photo.shape[0] * k)))
    small = cv2.resize(photo, size, interpolation=cv2.INTER_AREA)
    out = np.full((h, w), int(photo.mean()), np.uint8)
    y, x = (h - size[1]) // 2, (w - size[0]) // 2
    out[y : y + size[1], x : x + size[0]] = small
    return out


class PhotoFrames:
    """Photographs as the camera's view: each step shows one photo (in turn),
    its 8 frames with a little sensor noise; depth is a person at 1.2 m
    before a wall at 3 m."""

    def __init__(self, photos: Sequence[np.ndarray], seed: int = 1):
        if not photos:
            raise ValueError("no photographs")
        self.photos = [p if p.ndim == 2 else cv2.cvtColor(p, cv2.COLOR_RGB2GRAY) for p in photos]
        self.rng = np.random.default_rng(seed)
        self.cursor = 0
        self.over = False

    @staticmethod
    def from_folder(folder: str, seed: int = 1) -> "PhotoFrames":
        names = sorted(n for n in os.listdir(folder) if n.lower().endswith((".png", ".jpg", ".jpeg")))
        photos = [cv2.imread(os.path.join(folder, n), cv2.IMREAD_GRAYSCALE) for n in names]
        return PhotoFrames([p for p in photos if p is not None], seed)

    @staticmethod
    def scikit_image(seed: int = 1) -> "PhotoFrames":
        """scikit-image's bundled photographs: astronaut (a smiling face), camera (a man looking away)."""
        from skimage import data

        return PhotoFrames([data.astronaut(), data.camera()], seed)

    def _view(self):
        img = fit(self.photos[self.cursor % len(self.photos)]).astype(np.int16)
        gray = np.stack([np.clip(img + self.rng.integers(-2, 3, img.shape), 0, 255) for _ in range(8)])
        h, w = CAMERA[1], CAMERA[0]
        depth = np.full((8, h, w), 3.0, np.float32)
        depth[:, h // 6 :, w // 4 : 3 * w // 4] = 1.2
        return gray.astype(np.uint8), depth

    def observe(self):
        gray, depth = self._view()
        return gray, depth, None

    def act(self):
        self.cursor += 1
        gray, depth = self._view()
        return gray, depth, None

    def episode_over(self) -> bool:
        return False


class FakeRobotState:
    """What the fake robot's services share: the frames and recorded events
    of the step being served, drawn from the source when a command comes
    (so the touch rule and the capture agree, whichever runs first)."""

    def __init__(self, source):
        self.source = source
        self.frames = None
        self.recorded: Optional[dict] = None
        # The source's place before the last command, and that command's step id.
        self.before = None

    def on_command(self, command: Command):
        # A command sent again (whatever the reason) is the same step: the
        # fake serves it from where it was, so what it serves stays a
        # transition of the recording (a real robot acts again).
        key = (command.run_id, command.step_id)
        if command.retry is not None and self.before and self.before[0] == key:
            self.source.cursor, self.source.over = self.before[1]
        self.before = (key, (self.source.cursor, self.source.over))
        gray, depth, events = self.source.act() if command.command == "act" else self.source.observe()
        self.frames, self.recorded = (gray, depth), events


class FakeVideo(VideoService):
    def __init__(self, state: FakeRobotState):
        self.state = state

    def capture(self, frames: int) -> Capture:
        if self.state.frames is None:
            raise RuntimeError("the fake robot captures a command's frames: call on_command first (the driver does)")
        gray, depth = self.state.frames
        if gray.shape[1:] != (CAMERA[1], CAMERA[0]):
            gray = np.stack([cv2.resize(f, CAMERA, interpolation=cv2.INTER_LINEAR) for f in gray])
            depth = np.stack([cv2.resize(f, CAMERA, interpolation=cv2.INTER_NEAREST) for f in depth])
        if depth.dtype == np.uint8:
            # The dataset's 8-bit depth as the 3D sensor's millimetres (255 = no reading).
            mm = NEAR_MM + depth.astype(np.float64) / 255.0 * (FAR_MM - NEAR_MM)
            depth = np.where(depth == 255, 0, np.round(mm)).astype("<u2")
            encoding = "depth16_mm"
        else:
            encoding = "depth32f_m"
        now = time.time() * 1000.0
        return Capture(gray=gray[:frames], depth=depth[:frames], depth_encoding=encoding,
                       frame_ms=[now + 200.0 * i for i in range(frames)])


def recorded_events(state: FakeRobotState):
    """The driver's events from the dataset's record (a simulated place's
    frames show no faces for OpenCV to find)."""

    def events(_capture: Capture) -> Optional[dict]:
        r = state.recorded
        return None if r is None else {"eye_contact": r["eye_contact"], "smile": r["smile"]}

    return events


class FakeMotion(MotionService):
    def __init__(self, state: FakeRobotState, act_seconds: float):
        self.state = state
        self.act_seconds = act_seconds

    def _move(self, what: str):
        log.debug("motion: %s", what)
        if self.act_seconds > 0:
            time.sleep(self.act_seconds)

    def look_around(self):
        self._move("head to a random position")

    def look_at_human(self):
        self._move("head towards the nearest face")

    def wave(self):
        self._move("wave")

    def offer_hand(self):
        self._move("right arm raised")

    def rest(self):
        log.debug("motion: rest")


class FakeSpeech(SpeechService):
    def __init__(self):
        self.said: List[str] = []

    def say(self, text: str):
        self.said.append(text)
        log.debug("says %r", text)


class TouchRule(TouchService):
    """Touches by a rule: ``never``, ``always``, ``every:N`` (every Nth
    handshake), ``random:P`` (with probability P) or ``recorded`` (the
    dataset's handshake event of the step served)."""

    def __init__(self, rule: str, state: FakeRobotState, seed: int = 1):
        self.rule, self.state = rule, state
        self.count = 0
        self.rng = random.Random(seed)
        kind = rule.split(":")[0]
        if kind not in ("never", "always", "every", "random", "recorded"):
            raise ValueError(f"unknown touch rule {rule!r}: never, always, every:N, random:P or recorded")
        if kind in ("every", "random") and ":" not in rule:
            raise ValueError(f"touch rule {rule!r} needs a number ({kind}:N)")

    def wait_for_touch(self, seconds: float) -> float:
        self.count += 1
        kind, _, arg = self.rule.partition(":")
        if kind == "always":
            return 1.0
        if kind == "every":
            return 1.0 if self.count % int(arg) == 0 else 0.0
        if kind == "random":
            return 1.0 if self.rng.random() < float(arg) else 0.0
        if kind == "recorded":
            return 1.0 if (self.state.recorded or {}).get("handshake") else 0.0
        return 0.0

    def touched(self, reading: float) -> bool:
        return reading >= 0.5


def fake_robot(source, touch: str = "every:2", act_seconds: float = 0.0, seed: int = 1) -> Robot:
    """A fake robot over a frame source (DatasetFrames or PhotoFrames)."""
    state = FakeRobotState(source)
    return Robot(name="fake", video=FakeVideo(state), motion=FakeMotion(state, act_seconds), speech=FakeSpeech(),
                 touch=TouchRule(touch, state, seed), on_command=state.on_command,
                 episode_over=source.episode_over)


FAULT_KINDS = ("wrong_size", "truncated", "unknown_step", "nan_depth", "wrong_count", "swapped_size")


class Faults:
    """For tests: every ``every``-th reply is a bad one, of each kind in
    turn (0: none; ``swapped_size`` keeps the byte count, so it is caught
    only by the actor's memory of the camera's sizes); with ``stall_at`` the driver hangs on that command, its
    frames captured and never sent, as a robot that dies mid-step (the
    test then kills it)."""

    def __init__(self, every: int = 0, stall_at: int = 0, kinds: Sequence[str] = FAULT_KINDS):
        if every < 0 or stall_at < 0:
            raise ValueError("--faults-every and --stall-at take N >= 0")
        unknown = [k for k in kinds if k not in FAULT_KINDS]
        if unknown or not kinds:
            raise ValueError(f"fault kinds {unknown or kinds} are not among {', '.join(FAULT_KINDS)}")
        self.every, self.stall_at, self.kinds = every, stall_at, tuple(kinds)
        self.replies = 0
        self.sent: List[str] = []

    def __call__(self, command: Command, bundle: bytes):
        """None, or (the fault's kind, the bad reply)."""
        self.replies += 1
        if self.replies == self.stall_at:
            print(f"HRI-ROBOT-STALLED step_id={command.step_id}", flush=True)
            while True:
                time.sleep(3600)
        if not self.every or self.replies % self.every:
            return None
        kind = self.kinds[len(self.sent) % len(self.kinds)]
        self.sent.append(kind)
        header, gray, depth = decode_bundle(bundle)
        extra = {k: header.get(k) for k in ("touch", "events", "boot_id")}
        capture = Capture(gray=gray, depth=depth, depth_encoding=header["depth"]["encoding"],
                          frame_ms=header["frame_ms"])
        log.info("sending a faulty reply (%s) to step %s", kind, command.step_id)
        if kind == "truncated":
            return kind, bundle[:-1000]
        if kind == "unknown_step":
            return kind, encode_bundle(replace(command, step_id=command.step_id + 1000), capture,
                                       handshake=header.get("handshake"), **extra)
        if kind == "swapped_size":
            # The same bytes, width and height swapped: only the actor's
            # memory of this camera's sizes can tell.
            n, h, w = gray.shape
            capture = replace(capture, gray=gray.reshape(n, w, h), depth=depth.reshape(depth.shape[0], w, h))
        elif kind == "wrong_size":
            capture = replace(capture, gray=np.ascontiguousarray(gray[:, :10, :10]),
                              depth=np.ascontiguousarray(depth[:, :10, :10]))
        elif kind == "wrong_count":
            capture = replace(capture, gray=gray[:7], depth=depth[:7], frame_ms=[])
        elif kind == "nan_depth":
            metres = np.full(depth.shape, 2.0, DEPTH_ENCODINGS["depth32f_m"])
            metres[3, :4, :4] = np.nan
            capture = replace(capture, depth=metres, depth_encoding="depth32f_m")
        return kind, encode_bundle(command, capture, handshake=header.get("handshake"), **extra)
