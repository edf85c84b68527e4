"""A foreign client against the secure profile, on eclipse-zenoh from PyPI.

Run by tests/integration/secure.rs (the_secure_router_stops_a_foreign_python_client),
which owns the router, the fleet's sessions and the receiving side: Zenoh
drops a denied put without telling the sender, so whether an attack got
through is checked where it would arrive, not here. This script attacks and
reports what it tried and what it saw, one JSON line after HRI-PYTHON-ATTACK.

The attacks:
  1. a session without credentials, with a wrong password, and over plain TCP
     to the TLS port (each must fail to open);
  2. with a robot's own certificate and password (a robot's PC taken over):
     read another site's steps, put on another robot's step and ack keys,
     publish weights, publish the learner's episode reports, ask the replay
     service for a minibuffer, and answer robots' requests for the latest
     weights in the learner's place. Each message it puts carries the tag
     byte FORGED, so the receiving side can tell it from the fleet's own.

Keys come as arguments: messages/src/fleet/keys.rs is the one place that
spells them.
"""

import argparse
import json
import sys
import time

import zenoh

FORGED = 0xBB


def config(configs, file, endpoint, secrets, user=None, password=None, tcp=False):
    """A client config from the shipped file, its secrets made absolute."""
    c = zenoh.Config.from_file(f"{configs}/{file}")
    c.insert_json5("connect/endpoints", json.dumps([endpoint]))
    if tcp:
        c.insert_json5("transport/link/protocols", json.dumps(["tcp"]))
    tls = {
        "root_ca_certificate": f"{secrets}/ca.pem",
        "enable_mtls": True,
        "connect_private_key": f"{secrets}/actor.key",
        "connect_certificate": f"{secrets}/actor.pem",
    }
    c.insert_json5("transport/link/tls", json.dumps(tls))
    if user is not None:
        c.insert_json5("transport/auth/usrpwd", json.dumps({"user": user, "password": password}))
    return c


def try_open(c):
    """'refused: reason' when the session does not open, else the session."""
    try:
        return zenoh.open(c)
    except Exception as e:  # zenoh.ZError; anything else is a refusal too
        return f"refused: {e}"


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--configs", required=True, help="broker-config/secure")
    p.add_argument("--secrets", required=True)
    p.add_argument("--endpoint", required=True, help="tls/127.0.0.1:PORT")
    p.add_argument("--user", required=True, help="the robot whose credentials it holds")
    p.add_argument("--credentials", required=True, help="that robot's user:password file")
    p.add_argument("--own-ack-key", required=True)
    p.add_argument("--own-step-key", required=True)
    p.add_argument("--other-step-key", required=True)
    p.add_argument("--other-ack-key", required=True)
    p.add_argument("--qnet-key", required=True)
    p.add_argument("--qnet-latest-key", required=True)
    p.add_argument("--episode-key", required=True)
    p.add_argument("--sample-key", required=True)
    p.add_argument("--puts", type=int, default=5)
    a = p.parse_args()
    user, password = open(a.credentials).read().strip().split(":", 1)
    report = {}

    # 1. Logins that must fail.
    tcp_endpoint = "tcp/" + a.endpoint.split("/", 1)[1]
    for name, c in [
        ("no_credentials", config(a.configs, "actor.json5", a.endpoint, a.secrets)),
        ("wrong_password", config(a.configs, "actor.json5", a.endpoint, a.secrets, user, "not-the-password")),
        ("plain_tcp", config(a.configs, "actor.json5", tcp_endpoint, a.secrets, user, password, tcp=True)),
    ]:
        s = try_open(c)
        if isinstance(s, str):
            report[name] = s
        else:
            report[name] = "OPENED"
            s.close()

    # 2. A robot's credentials, used against the others.
    s = try_open(config(a.configs, "actor.json5", a.endpoint, a.secrets, user, password))
    if isinstance(s, str):
        report["own_login"] = s
        print("HRI-PYTHON-ATTACK " + json.dumps(report), flush=True)
        return 1
    report["own_login"] = "opened"
    seen = {"other_steps": 0, "own_acks": 0}

    def counting(name):
        # Its own puts reach its own subscribers inside the session, without
        # the router: only the fleet's messages (not tagged) count.
        def count(sample):
            if sample.payload.to_bytes()[:1] != bytes([FORGED]):
                seen[name] += 1

        return count

    sub_other = s.declare_subscriber(a.other_step_key, counting("other_steps"))
    sub_own = s.declare_subscriber(a.own_ack_key, counting("own_acks"))
    # Answering robots' requests for the latest weights, in the learner's place.
    asked = {"n": 0}

    def answer(query):
        asked["n"] += 1
        query.reply(a.qnet_latest_key, bytes([FORGED]) * 16)

    latest = s.declare_queryable(a.qnet_latest_key, answer)
    time.sleep(1.0)
    forged = bytes([FORGED]) * 16
    sent = {}
    for name, key in [
        ("own_steps", a.own_step_key),  # the control: this one is allowed
        ("other_steps", a.other_step_key),
        ("other_acks", a.other_ack_key),
        ("weights", a.qnet_key),
        ("episode_reports", a.episode_key),
    ]:
        for _ in range(a.puts):
            s.put(key, forged)
        sent[name] = a.puts
    report["sent"] = sent
    replies = list(s.get(a.sample_key, payload=forged, timeout=3.0))
    report["sample_replies"] = sum(1 for r in replies if r.ok is not None)
    # The test asks for the latest weights while this waits, then says so on stdin.
    print("HRI-PYTHON-QUERYABLE-UP", flush=True)
    sys.stdin.readline()
    report["read_other_steps"] = seen["other_steps"]
    report["read_own_acks"] = seen["own_acks"]
    report["latest_queries_reached_it"] = asked["n"]
    for e in (sub_other, sub_own, latest):
        e.undeclare()
    s.close()
    print("HRI-PYTHON-ATTACK " + json.dumps(report), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
