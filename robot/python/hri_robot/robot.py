"""The robot a driver drives, shaped like NAOqi's services (paper 4.1):
``video`` (ALVideoDevice: the forehead camera's gray frames and the 3D
sensor's depth), ``motion`` (ALMotion and ALTracker: head and arm), ``speech``
(ALTextToSpeech) and ``touch`` (the hand's touch sensor for the handshake).

A robot of another make implements these four services; :func:`perform`
maps the paper's four actions onto them, the way the author's
``robot_actions.py`` did on Pepper (docs/research/issue-20-robot-io.md 1):

- W: turn the head at random (a random head preset, then back);
- LTH: look towards the nearest person (face tracking);
- H: wave the hand and say "Hello";
- HS: raise the right hand and wait for a touch; when touched, say
  "Nice to meet you". The step's handshake event is whether it was touched.
"""

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Callable, Optional

from .protocol import Capture, Command

# The handshake's wait for a touch: the paper's 3 s ("the robot raises its
# right arm for three seconds").
HANDSHAKE_WAIT_S = 3.0


class VideoService(ABC):
    @abstractmethod
    def capture(self, frames: int) -> Capture:
        """The next ``frames`` gray and depth frames, back to back, at the camera's size."""


class MotionService(ABC):
    @abstractmethod
    def look_around(self) -> None:
        """W: turn the head to a random position and back."""

    @abstractmethod
    def look_at_human(self) -> None:
        """LTH: turn the head towards the nearest face, and keep it there for the step."""

    @abstractmethod
    def wave(self) -> None:
        """H: a waving gesture of the left arm."""

    @abstractmethod
    def offer_hand(self) -> None:
        """HS: raise the right arm, hand open."""

    @abstractmethod
    def rest(self) -> None:
        """Back to the resting posture (after HS)."""


class SpeechService(ABC):
    @abstractmethod
    def say(self, text: str) -> None:
        """Say ``text`` (may return before it is spoken)."""


class TouchService(ABC):
    @abstractmethod
    def wait_for_touch(self, seconds: float) -> float:
        """Watch the hand's sensor for ``seconds`` (or until it is touched);
        the strongest reading, 0 when untouched."""

    @abstractmethod
    def touched(self, reading: float) -> bool:
        """Whether a reading is a handshake (the sensor's own threshold)."""


@dataclass
class Robot:
    """A robot: its four services."""

    name: str
    video: VideoService
    motion: MotionService
    speech: SpeechService
    touch: TouchService
    # Told each command before its action and capture start (a fake robot
    # draws the step's frames here); a real robot needs none.
    on_command: Optional[Callable[[Command], None]] = None
    # Asked after each act whether the robot's interaction ended with it
    # (a fake robot at the end of a recorded episode); a real robot needs none.
    episode_over: Optional[Callable[[], bool]] = None


@dataclass(frozen=True)
class ActionResult:
    """What an action did: for HS, the touch reading and whether it was a handshake."""

    handshake: Optional[bool] = None
    touch: Optional[float] = None


def perform(robot: Robot, action: str) -> ActionResult:
    """Executes one of the paper's actions (W, LTH, H, HS) on ``robot``."""
    if action == "W":
        robot.motion.look_around()
        return ActionResult()
    if action == "LTH":
        robot.motion.look_at_human()
        return ActionResult()
    if action == "H":
        robot.motion.wave()
        robot.speech.say("Hello")
        return ActionResult()
    if action == "HS":
        robot.motion.offer_hand()
        reading = robot.touch.wait_for_touch(HANDSHAKE_WAIT_S)
        shook = robot.touch.touched(reading)
        if shook:
            robot.speech.say("Nice to meet you")
        robot.motion.rest()
        return ActionResult(handshake=shook, touch=reading)
    raise ValueError(f"unknown action {action!r}")
