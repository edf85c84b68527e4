"""The driver and the fake robot without a network: commands in, frame
bundles out, checked field by field; the fake robot walks a recorded
dataset in order; each fault kind breaks what it says it breaks."""

import json
import os

import cv2
import numpy as np
import pytest

from hri_robot.driver import Driver
from hri_robot.fake import FAULT_KINDS, DatasetFrames, Faults, PhotoFrames, fake_robot, recorded_events
from hri_robot.naoqi import connect
from hri_robot.protocol import BUNDLE_MAGIC, decode_bundle


def command(step_id, action=None, **extra):
    c = {"v": 1, "step_id": step_id, "attempt": 1, "command": "act" if action else "observe", "frames": 8,
         "episode": 0, "index": 0, "policy_version": 3, "greedy": True}
    if action:
        c["action"] = action
    c.update(extra)
    return json.dumps(c).encode()


def write_dataset(folder, rows, side=20, episodes=1):
    """A dataset in the fleet's format, ``episodes`` times ``rows``: row i
    of episode e has frames of gray value 10*i + e, depth 255 at i == 0."""
    lines = ["episode,step,action,handshake,eye_contact,smile,terminal,label"]
    for e in range(episodes):
        d = os.path.join(folder, "frames", f"ep{e:04}")
        os.makedirs(d, exist_ok=True)
        for i, (action, hs, eye, smile) in enumerate(rows):
            lines.append(f"{e},{i},{action},{hs},{eye},{smile},{int(i == len(rows) - 1)},")
            for k in range(8):
                cv2.imwrite(os.path.join(d, f"gray_{i:06}_{k}.png"), np.full((side, side), 10 * i + e, np.uint8))
                cv2.imwrite(os.path.join(d, f"depth_{i:06}_{k}.png"),
                            np.full((side, side), 255 if i == 0 else 0, np.uint8))
    with open(os.path.join(folder, "steps.csv"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(folder, "manifest.json"), "w") as f:
        json.dump({"frame_size": side, "steps": len(rows) * episodes}, f)


@pytest.fixture
def dataset(tmp_path):
    write_dataset(str(tmp_path), [("HS", 1, 0, 1), ("W", 0, 1, 0), ("H", 0, 0, 0)])
    return str(tmp_path)


def test_the_fake_robot_serves_a_dataset_in_order_with_its_recorded_events(dataset, tmp_path):
    robot = fake_robot(DatasetFrames(dataset), touch="recorded")
    log = tmp_path / "served.jsonl"
    driver = Driver(robot, events=recorded_events(robot.video.state), served_log=str(log))
    ok, data = driver.handle(command(1))
    assert ok and data[:4] == BUNDLE_MAGIC
    header, gray, depth = decode_bundle(data)
    assert (header["step_id"], header["command"]) == (1, "observe")
    assert gray.shape == (8, 240, 320) and depth.shape == (8, 240, 320)
    assert header["depth"]["encoding"] == "depth16_mm"
    assert "events" not in header and "handshake" not in header
    assert (gray == 0).all() and (depth == 0).all()  # row 0: depth 255 = no reading = 0 mm
    # HS from row 0: the next row's frames, row 0's recorded handshake and events.
    ok, data = driver.handle(command(2, "HS"))
    header, gray, depth = decode_bundle(data)
    assert (gray == 10).all() and (depth == 400).all()
    assert header["handshake"] is True and header["events"] == {"eye_contact": False, "smile": True}
    assert len(header["frame_ms"]) == 8
    ok, data = driver.handle(command(3, "W"))
    header, gray, _ = decode_bundle(data)
    assert (gray == 20).all() and "handshake" not in header
    assert header["events"] == {"eye_contact": True, "smile": False}
    served = [json.loads(l) for l in log.read_text().splitlines()]
    assert [(s["step_id"], s["command"], s["policy_version"]) for s in served] == [
        (1, "observe", 3), (2, "act", 3), (3, "act", 3)]
    assert robot.speech.said == ["Nice to meet you"]


def test_every_transition_served_is_a_recorded_one_across_episodes(tmp_path):
    write_dataset(str(tmp_path), [("W", 0, 0, 0), ("H", 0, 1, 1)], episodes=2)
    robot = fake_robot(DatasetFrames(str(tmp_path)), touch="recorded")
    driver = Driver(robot, events=recorded_events(robot.video.state))

    def step(step_id, action=None, **extra):
        header, gray, _ = decode_bundle(driver.handle(command(step_id, action, **extra))[1])
        return int(gray[0, 0, 0]), header.get("episode_over", False), header.get("events")

    assert step(1) == (0, False, None)  # episode 0, row 0
    assert step(2, "W") == (10, False, {"eye_contact": False, "smile": False})  # row 1
    # Row 1 ends its episode: no recorded next state, the episode is over.
    assert step(3, "W") == (10, True, {"eye_contact": True, "smile": True})
    assert step(4) == (1, False, None)  # episode 1, row 0
    assert step(5, "H")[:2] == (11, False)
    # The same step sent again after a refused reply is served from where it was.
    assert step(5, "H", attempt=2, retry="refused")[:2] == (11, False)
    # After no answer, the driver sends its reply again without acting.
    said = list(robot.speech.said)
    assert step(5, "H", attempt=3, retry="unanswered")[:2] == (11, False)
    assert robot.speech.said == said
    assert step(6, "W")[:2] == (11, True)
    assert step(7) == (0, False, None)  # the recording loops


def test_bad_commands_get_an_error_reply_and_the_driver_goes_on(dataset):
    driver = Driver(fake_robot(DatasetFrames(dataset)))
    for bad in [b"not json", command(1, "DANCE"), command(1, v=2), command(1, frames=4), b"[]"]:
        ok, data = driver.handle(bad)
        assert not ok and "error" in json.loads(data)
    assert driver.handle(command(2))[0]


def test_each_fault_breaks_the_reply_as_it_says(dataset):
    faults = Faults(1)
    driver = Driver(fake_robot(DatasetFrames(dataset), touch="always"), fault=faults)
    seen = {}
    for i, kind in enumerate(FAULT_KINDS):
        ok, data = driver.handle(command(10 + i, "HS"))
        assert ok
        seen[kind] = data
    assert faults.sent == list(FAULT_KINDS)
    h, gray, _ = decode_bundle(seen["swapped_size"])
    assert (h["gray"]["width"], h["gray"]["height"]) == (240, 320)
    good_len = 8 * 240 * 320 * 3  # gray8 + depth16_mm
    h, _, _ = decode_bundle(seen["wrong_size"])
    assert (h["gray"]["width"], h["gray"]["height"]) == (10, 10)
    n = int.from_bytes(seen["truncated"][4:8], "little")
    assert len(seen["truncated"]) - 8 - n == good_len - 1000
    assert decode_bundle(seen["unknown_step"])[0]["step_id"] == 1012
    h, _, depth = decode_bundle(seen["nan_depth"])
    assert h["depth"]["encoding"] == "depth32f_m" and np.isnan(depth[3]).sum() == 16
    h, gray, _ = decode_bundle(seen["wrong_count"])
    assert h["gray"]["frames"] == 7 and gray.shape[0] == 7


def test_photographs_are_served_at_the_camera_size_with_the_opencv_events():
    from hri_robot.driver import opencv_events

    driver = Driver(fake_robot(PhotoFrames.scikit_image(), touch="never"), events=opencv_events())
    driver.handle(command(1))
    header, gray, depth = decode_bundle(driver.handle(command(2, "W"))[1])  # camera(): a man looking away
    assert gray.shape == (8, 240, 320) and header["depth"]["encoding"] == "depth32f_m"
    assert header["events"] == {"eye_contact": False, "smile": False}
    header, _, _ = decode_bundle(driver.handle(command(3, "LTH"))[1])  # astronaut(): smiling, at us
    assert header["events"] == {"eye_contact": True, "smile": True}


def test_without_qi_the_naoqi_robot_says_what_to_install():
    with pytest.raises(RuntimeError, match="module qi"):
        connect("tcp://192.0.2.1:9559")
