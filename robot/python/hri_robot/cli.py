"""``hri-robot``: run a robot's driver on the fleet's router.

    hri-robot naoqi --qi-url tcp://PEPPER_IP:9559 --site S --robot R --connect tcp/ROUTER:7447
    hri-robot fake --dataset DIR --site S --robot R --connect tcp/127.0.0.1:7447
    hri-robot fake --photos DIR ...      (or --scikit-image: the photos scikit-image ships)
    hri-robot detect                     (the detector on stdin/stdout, started by the actor)

The actor of the same site and robot (``hri-actor run --env robot``) then
acts through it. Stops on ctrl-c or SIGTERM, after the step in hand.
"""

import argparse
import json
import logging
import os
import signal
import sys
import threading

from .driver import Driver, opencv_events


# The secure profile's files, as the fleet's Rust side reads them
# (broker-config/src/session.rs): paths relative to HRI_ZENOH_SECRETS, the
# user and password from the file HRI_ZENOH_CREDENTIALS names.
SECRETS_ENV, CREDENTIALS_ENV = "HRI_ZENOH_SECRETS", "HRI_ZENOH_CREDENTIALS"
PATH_KEYS = [
    "transport/link/tls/root_ca_certificate",
    "transport/link/tls/connect_private_key",
    "transport/link/tls/connect_certificate",
]


def open_session(connect, config_file=None):
    """A Zenoh client session: a config file's settings (the secure
    profile's broker-config/secure/actor.json5, with HRI_ZENOH_SECRETS and
    HRI_ZENOH_CREDENTIALS as for the actor), or a client with multicast
    scouting off."""
    import zenoh

    zenoh.init_log_from_env_or("error")
    conf = zenoh.Config.from_file(config_file) if config_file else zenoh.Config()
    if config_file:
        base = os.environ.get(SECRETS_ENV) or os.path.dirname(os.path.abspath(config_file))
        for key in PATH_KEYS:
            try:
                value = json.loads(conf.get_json(key))
            except Exception:  # the key is not in this config
                continue
            if isinstance(value, str) and not os.path.isabs(value):
                conf.insert_json5(key, json.dumps(os.path.join(base, value)))
    credentials = os.environ.get(CREDENTIALS_ENV)
    if credentials:
        if os.stat(credentials).st_mode & 0o077:
            raise ValueError(f"{credentials} can be read by others: chmod 600 it")
        user, _, password = open(credentials).read().strip().partition(":")
        conf.insert_json5("transport/auth/usrpwd/user", json.dumps(user))
        conf.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
    conf.insert_json5("mode", json.dumps("client"))
    conf.insert_json5("scouting/multicast/enabled", "false")
    if connect:
        conf.insert_json5("connect/endpoints", json.dumps(connect))
    return zenoh.open(conf)


def detect_stdio(stdin, stdout) -> int:
    """The actor's own detector (``hri-actor run --env robot --detector opencv``):
    per step, a JSON line ``{"frames": 8, "width": W, "height": H}`` and the
    frames' raw bytes in; a JSON line ``{"eye_contact": .., "smile": ..}`` out
    (or ``{"error": ..}``). Ends at end of input."""
    import numpy as np

    from .detector import EventDetector

    detector = EventDetector()
    while True:
        line = stdin.readline()
        if not line:
            return 0
        try:
            h = json.loads(line)
            n, w, hh = int(h["frames"]), int(h["width"]), int(h["height"])
            data = stdin.read(n * w * hh)
            if len(data) != n * w * hh:
                raise ValueError(f"{len(data)} bytes of frames for {n}x{w}x{hh}")
            e = detector.step(list(np.frombuffer(data, np.uint8).reshape(n, hh, w)))
            out = {"eye_contact": e.eye_contact, "smile": e.smile}
        except (ValueError, KeyError, TypeError) as e:
            out = {"error": str(e)}
        stdout.write((json.dumps(out) + "\n").encode())
        stdout.flush()


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hri-robot", description="A robot's driver for the hri-fleet")
    sub = p.add_subparsers(dest="robot", required=True)
    sub.add_parser("detect", help="the paper's OpenCV detector on stdin/stdout, for the actor")
    for name, help_ in [("naoqi", "Pepper or NAO over NAOqi (the qi module)"),
                        ("fake", "a fake robot serving recorded or photographed frames")]:
        s = sub.add_parser(name, help=help_)
        s.add_argument("--site", required=True)
        s.add_argument("--robot", dest="robot_id", required=True)
        s.add_argument("--connect", action="append", default=[], help="router endpoint (repeatable)")
        s.add_argument("--zenoh", help="a Zenoh config file (e.g. the secure profile's robot config)")
        s.add_argument("--served-log", help="append one JSON line per reply to this file")
        s.add_argument("--detector", choices=["opencv", "none"], default="opencv",
                       help="send the paper's OpenCV detections (default) or none (the actor detects)")
        s.add_argument("-v", "--verbose", action="store_true")
        if name == "naoqi":
            s.add_argument("--qi-url", required=True, help="tcp://PEPPER_IP:9559")
        else:
            src = s.add_mutually_exclusive_group(required=True)
            src.add_argument("--dataset", help="a recorded dataset folder (docs/dataset-format.md)")
            src.add_argument("--photos", help="a folder of photographs (PNG or JPEG)")
            src.add_argument("--scikit-image", action="store_true", help="scikit-image's bundled photographs")
            s.add_argument("--touch", default=None,
                           help="never, always, every:N, random:P, recorded (default: recorded with "
                                "--dataset, every:2 otherwise)")
            s.add_argument("--act-seconds", type=float, default=0.0, help="how long each motion takes")
            s.add_argument("--faults-every", type=int, default=0,
                           help="tests: every Nth reply is a bad one (wrong size, truncated, unknown "
                                "step id, NaN depth, wrong frame count, in turn)")
            s.add_argument("--fault-kinds", default=None,
                           help="tests: the faults to send, comma-separated (default: all, in turn)")
            s.add_argument("--stall-at", type=int, default=0,
                           help="tests: hang on the Nth command, mid-step (to be killed)")
            s.add_argument("--seed", type=int, default=1)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if args.robot == "detect":
        return detect_stdio(sys.stdin.buffer, sys.stdout.buffer)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    fault = None
    try:
        if args.robot == "naoqi":
            from .naoqi import naoqi_robot

            robot = naoqi_robot(args.qi_url)
            events = opencv_events() if args.detector == "opencv" else None
        else:
            from .fake import FAULT_KINDS, DatasetFrames, Faults, PhotoFrames, fake_robot, recorded_events

            if args.dataset:
                source = DatasetFrames(args.dataset)
            elif args.photos:
                source = PhotoFrames.from_folder(args.photos, args.seed)
            else:
                source = PhotoFrames.scikit_image(args.seed)
            touch = args.touch or ("recorded" if args.dataset else "every:2")
            robot = fake_robot(source, touch, args.act_seconds, args.seed)
            if args.detector == "none":
                events = None
            elif args.dataset:
                # A simulated place's frames have no faces for OpenCV: its record says what it showed.
                events = recorded_events(robot.video.state)
            else:
                events = opencv_events()
            if args.faults_every or args.stall_at:
                kinds = args.fault_kinds.split(",") if args.fault_kinds else FAULT_KINDS
                fault = Faults(args.faults_every, args.stall_at, kinds)
    except (RuntimeError, ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    driver = Driver(robot, events=events, served_log=args.served_log, fault=fault)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        session = open_session(args.connect, args.zenoh)
    except (ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        driver.serve(session, args.site, args.robot_id, stop)
    finally:
        session.close()
    print(f"HRI-ROBOT-DONE answered={driver.answered}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
