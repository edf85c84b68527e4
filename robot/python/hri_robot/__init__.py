"""The robot side of the hri-fleet (docs/robot-protocol.md).

- `hri_robot.protocol`: the command and the frame bundle, in numpy;
- `hri_robot.robot`: the `Robot` a driver drives, shaped like NAOqi's
  services (video, motion, speech, touch), and the paper's four actions;
- `hri_robot.driver`: the driver, answering the actor's commands over Zenoh;
- `hri_robot.naoqi`: Pepper over NAOqi's `qi` module;
- `hri_robot.fake`: a fake robot serving a recorded dataset or photographs;
- `hri_robot.detector`: the paper's OpenCV event detector;
- `hri_robot.cli`: the `hri-robot` command.
"""

from .detector import EventDetector, FrameEvents, StepEvents
from .driver import Driver
from .protocol import Capture, Command
from .robot import Robot

__all__ = ["Capture", "Command", "Driver", "EventDetector", "FrameEvents", "Robot", "StepEvents"]
