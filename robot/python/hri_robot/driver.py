"""The driver: a robot's side of the robot protocol (docs/robot-protocol.md).

It declares the queryable ``hri/v1/site/{site}/robot/{robot}/io/act`` and
answers each command of the actor: for ``observe`` it captures the step's 8
gray and 8 depth frames; for ``act`` it executes the action while it
captures them (in a thread beside the capture, as the author's
``robot_listen.py`` did), and sends them back with the touch reading and,
where it runs one, its detector's eye contact and smile.

One command at a time, in the order they come: a robot has one body.
"""

import json
import logging
import threading
import time
import uuid
from typing import Callable, Optional

from .protocol import Capture, Command, ProtocolError, act_key, encode_bundle, error_reply
from .robot import ActionResult, Robot, perform

log = logging.getLogger("hri_robot.driver")

# How a step's eye contact and smile are found: the frames in, a dict
# {"eye_contact": bool, "smile": bool} out; None sends no events (the
# actor then runs its own detector, or refuses the step).
EventsFn = Callable[[Capture], Optional[dict]]


def opencv_events(detector=None) -> EventsFn:
    """The paper's OpenCV detector over the step's gray frames."""
    if detector is None:
        from .detector import EventDetector

        detector = EventDetector()

    def events(capture: Capture) -> dict:
        e = detector.step(list(capture.gray))
        return {"eye_contact": e.eye_contact, "smile": e.smile}

    return events


class Driver:
    def __init__(
        self,
        robot: Robot,
        events: Optional[EventsFn] = None,
        served_log: Optional[str] = None,
        fault: Optional[Callable[[Command, bytes], Optional[bytes]]] = None,
    ):
        self.robot = robot
        self.events = events
        # A new id each start: the actor's log notes a restart.
        self.boot_id = uuid.uuid4().hex[:12]
        self.served_log = open(served_log, "a", buffering=1) if served_log else None
        # Test hook: given a command and the good reply, (kind, a bad reply) to send instead.
        self.fault = fault
        self.answered = 0
        # The last good reply, sent again (not acted again) when the actor
        # says it got no answer to that step id.
        self.last = None

    def handle(self, payload: bytes):
        """Answers one command: (True, bundle) or (False, error payload)."""
        try:
            command = Command.parse(payload)
        except (ProtocolError, KeyError, ValueError, TypeError) as e:
            return False, error_reply(None, str(e))
        if command.retry == "unanswered" and self.last is not None and self.last[0] == (command.run_id, command.step_id):
            # The robot did this step; its reply was lost. Acting again would
            # show the actor the consequences of two actions as one.
            _, bundle, events, result, over = self.last
            self._note(command, events, result, None, resent=True, episode_over=over)
            return True, bundle
        result = ActionResult()
        try:
            if self.robot.on_command is not None:
                self.robot.on_command(command)
            if command.command == "act":
                # The action runs while the frames are captured: they show its consequences.
                outcome = {}
                worker = threading.Thread(target=lambda: outcome.update(r=perform(self.robot, command.action)))
                worker.start()
                capture = self.robot.video.capture(command.frames)
                worker.join()
                result = outcome.get("r")
                if result is None:
                    raise RuntimeError(f"the action {command.action} failed (see the driver's log)")
            else:
                capture = self.robot.video.capture(command.frames)
            events = self.events(capture) if (self.events and command.command == "act") else None
        except Exception as e:  # the robot's own failure: tell the actor, which sends again
            log.exception("step %s failed", command.step_id)
            return False, error_reply(command.step_id, f"{type(e).__name__}: {e}")
        over = command.command == "act" and self.robot.episode_over is not None and self.robot.episode_over()
        bundle = encode_bundle(
            command,
            capture,
            handshake=result.handshake if command.action == "HS" else None,
            touch=result.touch,
            events=events,
            boot_id=self.boot_id,
            episode_over=over,
        )
        bad = self.fault(command, bundle) if self.fault else None
        self._note(command, events, result, bad[0] if bad else None, episode_over=over)
        if bad is not None:
            return True, bad[1]
        self.last = ((command.run_id, command.step_id), bundle, events, result, over)
        return True, bundle

    def _note(self, command: Command, events, result: ActionResult, fault, resent=False, episode_over=False):
        """One JSON line per reply, written before it is sent (the tests compare)."""
        if self.served_log is None:
            return
        self.served_log.write(
            json.dumps(
                {
                    "step_id": command.step_id,
                    "attempt": command.attempt,
                    "command": command.command,
                    "action": command.action,
                    "policy_version": command.policy_version,
                    "handshake": result.handshake,
                    "events": events,
                    "faulty": fault is not None,
                    "fault": fault,
                    "resent": resent,
                    "episode_over": episode_over,
                    "retry": command.retry,
                    "boot_id": self.boot_id,
                }
            )
            + "\n"
        )

    def serve(self, session, site: str, robot: str, stop: Optional[threading.Event] = None):
        """Answers commands until ``stop`` is set (or forever)."""
        key = act_key(site, robot)
        queryable = session.declare_queryable(key)
        log.info("driver %s up on %s (boot %s)", self.robot.name, key, self.boot_id)
        print(f"HRI-ROBOT-UP {key} {self.boot_id}", flush=True)
        try:
            while stop is None or not stop.is_set():
                query = queryable.try_recv()
                if query is None:
                    time.sleep(0.002)
                    continue
                # Commands that queued while the robot was busy are stale but
                # the newest: the actor sent them again because it gave up
                # on the older ones, which are dropped unanswered.
                newer = queryable.try_recv()
                while newer is not None:
                    query.drop()
                    query, newer = newer, queryable.try_recv()
                with query:
                    payload = query.payload.to_bytes() if query.payload is not None else b""
                    ok, data = self.handle(payload)
                    if ok:
                        query.reply(key, data)
                    else:
                        query.reply_err(data)
                self.answered += 1
        finally:
            queryable.undeclare()
