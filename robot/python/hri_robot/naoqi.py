"""Pepper (or NAO) over NAOqi 2.x's Python API, the ``qi`` module.

Not testable here (no robot, and the ``qi`` wheel is the robot maker's), so
kept thin: each service is a few NAOqi calls, with the constants and the
author's choices it follows (docs/research/issue-20-robot-io.md 1-2):

- video: the forehead camera (0) and the depth camera (2) at kQVGA
  (320x240), colour space 0 (Y: 8-bit gray, and 8-bit depth clamped to
  0.4-3.68 m), 5 fps, read with ``getImageRemote`` back to back;
- motion: W turns the head to one of the author's random presets and back;
  LTH tracks a face with ALTracker; H plays the stock "Hey" gesture; HS
  raises the right arm with the hand open;
- speech: ALTextToSpeech, not waited for;
- touch: the right hand's three touch sensors (ALMemory), polled at 10 Hz.
  The paper's robot had an external force sensor on its hand instead;
  a site with one replaces ``NaoqiTouch``.

Use: ``hri-robot naoqi --qi-url tcp://PEPPER_IP:9559 --site S --robot R
--connect tcp/ROUTER:7447`` on the PC beside the robot (docs/guide.md, "Connect a
Pepper").
"""

import random
import time

import numpy as np

from .protocol import Capture
from .robot import MotionService, Robot, SpeechService, TouchService, VideoService

TOP_CAMERA, DEPTH_CAMERA = 0, 2
K_QVGA = 1  # 320x240
K_Y_COLOR_SPACE = 0  # Y channel; 8-bit depth on the depth camera
FPS = 5
# Head presets (yaw, pitch) in radians for W, and the rest pose, from the
# author's robot_actions.py '1' branch (L25-63).
HEAD_PRESETS = [(0.5, -0.26), (-0.5, -0.26), (0.3, 0.0), (-0.3, 0.0), (0.0, 0.2)]
HEAD_REST = (0.0, -0.26179)
HAND_TOUCH_KEYS = ["HandRightBackTouched", "HandRightLeftTouched", "HandRightRightTouched"]


def connect(url: str):
    """A qi session to the robot at ``url`` (tcp://IP:9559)."""
    try:
        import qi  # noqa: F401  (the robot maker's SDK)
    except ImportError as e:
        raise RuntimeError(
            "the NAOqi Python SDK (module qi) is not installed: install the qi wheel for this Python "
            "from the robot maker (pip install qi), then run again"
        ) from e
    app = qi.Application(["hri-robot", f"--qi-url={url}"])
    app.start()
    return app.session


class NaoqiVideo(VideoService):
    def __init__(self, session):
        self.device = session.service("ALVideoDevice")
        self.gray = self.device.subscribeCamera("hri_gray", TOP_CAMERA, K_QVGA, K_Y_COLOR_SPACE, FPS)
        self.depth = self.device.subscribeCamera("hri_depth", DEPTH_CAMERA, K_QVGA, K_Y_COLOR_SPACE, FPS)

    @staticmethod
    def _frame(image):
        # [0] width, [1] height, [4]/[5] seconds/microseconds, [6] the bytes.
        w, h = image[0], image[1]
        data = np.frombuffer(bytes(image[6]), np.uint8)[: w * h].reshape(h, w)
        return data, image[4] * 1000.0 + image[5] / 1000.0

    def capture(self, frames: int) -> Capture:
        gray, depth, times = [], [], []
        for _ in range(frames):
            g, t = self._frame(self.device.getImageRemote(self.gray))
            d, _ = self._frame(self.device.getImageRemote(self.depth))
            gray.append(g)
            depth.append(d)
            times.append(t)
        return Capture(gray=np.stack(gray), depth=np.stack(depth), depth_encoding="depth8", frame_ms=times)

    def close(self):
        self.device.unsubscribe(self.gray)
        self.device.unsubscribe(self.depth)


class NaoqiMotion(MotionService):
    def __init__(self, session):
        self.motion = session.service("ALMotion")
        self.tracker = session.service("ALTracker")
        self.animation = session.service("ALAnimationPlayer")
        self.motion.wakeUp()

    def _head(self, yaw_pitch, seconds=0.7):
        self.motion.angleInterpolation(["HeadYaw", "HeadPitch"], list(yaw_pitch), [seconds, seconds], True)

    def look_around(self):
        self._head(random.choice(HEAD_PRESETS))
        time.sleep(1.5)
        self._head(HEAD_REST)

    def look_at_human(self):
        self.tracker.registerTarget("Face", 0.15)
        self.tracker.track("Face")
        time.sleep(3.0)
        self.tracker.stopTracker()
        self.tracker.unregisterAllTargets()

    def wave(self):
        self.animation.run("animations/Stand/Gestures/Hey_1")

    def offer_hand(self):
        self.motion.setExternalCollisionProtectionEnabled("Arms", False)
        self.motion.angleInterpolation(["RShoulderPitch", "RHand"], [-0.2058, 0.98], [2.0, 2.0], True)

    def rest(self):
        self.motion.angleInterpolation(["RShoulderPitch", "RHand"], [1.5, 0.5], [1.5, 1.5], True)
        self.motion.setExternalCollisionProtectionEnabled("Arms", True)


class NaoqiSpeech(SpeechService):
    def __init__(self, session):
        self.tts = session.service("ALTextToSpeech")

    def say(self, text: str):
        self.tts.say(text, _async=True)


class NaoqiTouch(TouchService):
    def __init__(self, session):
        self.memory = session.service("ALMemory")

    def wait_for_touch(self, seconds: float) -> float:
        end, strongest = time.time() + seconds, 0.0
        while time.time() < end:
            strongest = max([strongest] + [float(self.memory.getData(k) or 0.0) for k in HAND_TOUCH_KEYS])
            if strongest >= 1.0:
                break
            time.sleep(0.1)
        return strongest

    def touched(self, reading: float) -> bool:
        return reading >= 1.0


def naoqi_robot(url: str) -> Robot:
    """Pepper at ``url``, as the driver's Robot."""
    session = connect(url)
    return Robot(
        name=f"pepper at {url}",
        video=NaoqiVideo(session),
        motion=NaoqiMotion(session),
        speech=NaoqiSpeech(session),
        touch=NaoqiTouch(session),
    )
