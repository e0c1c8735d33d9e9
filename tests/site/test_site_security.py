#!/usr/bin/env python3
"""A secured site across hosts, and intruders (docs/deployment.md, "Security").

Hosts are network namespaces on one bridge (sitenet.py): `server`, `cab` (policy server,
display), `robot` (coteach-sim replaying demonstrations) and `intruder`. The site is made by
the real command (`coteach security init`, `issue` per service); every service runs in site
mode on its host's interface, secured, discovering by unicast peers. Checked, each with a
bounded wait on evidence (the display's snapshot file):

1. the secured site comes up: the cab's display shows instructions for the robot;
2. hot swap across hosts: a policy handed over with the trainer's identity from `server` is
   served in the cab (time to the first instruction of the new version);
3. an intruder without credentials publishes a valid policy (correct content hash, version
   999, producer "trainer") and instructions for the robot: the served version and the
   instructions do not change, and the policy server counts the refused participant;
4. an intruder with a valid identity but no publish rights (the display's) cannot even create
   the policy and instruction writers;
5. a capture on the cab's link holds no policy text in clear (and, as a control, does hold
   the status topic's clear-text counter names);
6. nothing left the site: no packet on any host's leak interface.

Usage: test_site_security.py BUILD_DIR SOURCE_DIR   (root; skipped with exit 77 otherwise)
"""
import json
import os
import re
import shutil
import socket
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sitenet  # noqa: E402

DOMAIN = 62
ETH_P_ALL = 0x0003


class Capture:
    """Every frame crossing one bridge port (an AF_PACKET socket in the world namespace)."""

    def __init__(self, device):
        self.sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        self.sock.bind((device, 0))
        self.sock.settimeout(0.2)
        self.frames = []
        self.running = True
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while self.running:
            try:
                self.frames.append(self.sock.recv(65535))
            except socket.timeout:
                continue
            except OSError:
                break

    def stop(self):
        self.running = False
        self.thread.join(2.0)
        self.sock.close()
        return b"".join(self.frames)


def main():
    return sitenet.run_test(["server", "cab", "robot", "intruder"], "coteach-site-security-", run)


def last_json_line(path):
    """The peer's report: its last JSON line (Fast DDS logs its errors to stdout too)."""
    with open(path) as f:
        lines = [l for l in f.read().splitlines() if l.startswith("{")]
    return json.loads(lines[-1]) if lines else {}


def content_hash(policy_file):
    with open(policy_file) as f:
        for line in f:
            if line.startswith("content_hash:"):
                return line.split(":", 1)[1].strip().strip('"')
    raise RuntimeError("no content_hash in " + policy_file)


def run(site, build, source, work, failures):
    robot_file = os.path.join(source, "config/robots/excavator.yaml")
    cli = os.path.join(build, "services/cli/coteach")
    peer = os.path.join(build, "tests/coteach-site-peer")
    exe = {n: os.path.join(build, "services", d, "coteach-" + b) for n, d, b in (
        ("policy_server", "policy_server", "policy-server"), ("display", "display", "display"),
        ("sim", "sim_node", "sim"))}
    peers = list(site.hosts.values())

    check = sitenet.checker(failures)

    # The site's PKI, by the real command.
    security = os.path.join(work, "security")
    sitenet.sh(cli, "security", "init", "--out", security)
    for name in ("trainer", "policy_server", "display", "sim"):
        sitenet.sh(cli, "security", "issue", name, "--dir", security)

    # Policies: v1 in the cab's store, v2 handed over by the trainer's identity, and the
    # intruder's (trained on other data, so a valid file with a correct hash).
    store = os.path.join(work, "store")
    os.makedirs(store)
    policies = {}
    for seed in (1, 2, 3):
        data = os.path.join(work, f"train{seed}")
        sitenet.sh(cli, "--log-level", "warn", "simulate", "--demos", "6", "--seed", str(seed),
                   "--out", data)
        policies[seed] = os.path.join(work, f"policy{seed}.yaml")
        sitenet.sh(cli, "--log-level", "warn", "train", os.path.join(data, "manifest.yaml"),
                   "--out", policies[seed])
    shutil.copy(policies[1], os.path.join(store, "policy-v000001.yaml"))

    def config(name, host, body, identity=None, secured=True):
        path = os.path.join(work, name + ".yaml")
        sec = (security, identity or name) if secured else None
        sitenet.service_config(path, name, site.hosts[host], DOMAIN, None, body,
                               security=sec, peers=peers)
        return path

    snap = os.path.join(work, "display.json")
    ps_cfg = config("policy_server", "cab", f"robot: {robot_file}\nmodel_store: {store}\n")
    site.start("cab", "policy_server", [exe["policy_server"], "--config", ps_cfg])
    d_cfg = config("display", "cab", f"robot: {robot_file}\nhttp_enabled: false\n"
                                     f"snapshot_file: {snap}\nsnapshot_period_ms: 100\n")
    site.start("cab", "display", [exe["display"], "--config", d_cfg])
    sim_cfg = config("sim", "robot", f"robot: {robot_file}\ncycles: 3\nloop: true\n")
    site.start("robot", "sim", [exe["sim"], "--config", sim_cfg])

    def view():
        d = sitenet.read_json(snap) or {}
        robot = d.get("robots", {}).get("sim1", {})
        inst = robot.get("instruction", {})
        server = d.get("services", {}).get("policy_server", {})
        return {"instructions": robot.get("instructions", 0), "status": inst.get("status"),
                "version": inst.get("policy_version"), "served": server.get("policy_version"),
                "refused": server.get("counters", {}).get("refused_participants"),
                "security": server.get("security")}

    t0 = time.monotonic()
    check("secured site up: the cab's display shows instructions for the robot",
          sitenet.wait_for(lambda: view()["status"] == "ok" and view()["instructions"] > 0,
                           40.0))
    print(f"     first instruction in the cab after {time.monotonic() - t0:.1f} s")

    capture = Capture("p2")  # the cab's bridge port (hosts are numbered from 1)

    # Hot swap across hosts, with the trainer's identity.
    t_cfg = config("trainer", "server", "")
    t1 = time.monotonic()
    handover = site.start("server", "trainer_peer",
                          [peer, "--config", t_cfg, "--policy", policies[2], "--version", "2",
                           "--seconds", "4"])
    swapped = sitenet.wait_for(lambda: view()["version"] == 2, 20.0, period=0.05)
    check("hot swap across hosts: the trainer's policy v2 is served in the cab", swapped)
    if swapped:
        print(f"     first v2 instruction in the cab {time.monotonic() - t1:.2f} s after the "
              "hand-over started (includes the peer's start-up and authentication)")
    handover.wait(30)

    def watch(seconds):
        """Samples the display for `seconds`: (samples, samples showing version 999)."""
        n = bad = 0
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            v = view()
            n += 1
            bad += v["version"] == 999 or v["served"] == 999
            time.sleep(0.1)
        return n, bad

    def attempt(name, cfg):
        before = view()
        out = os.path.join(work, name + ".json")
        with open(out, "w") as f:
            p = sitenet.subprocess.Popen(
                ["ip", "netns", "exec", "intruder", peer, "--config", cfg, "--policy",
                 policies[3], "--version", "999", "--instructions", "sim1", "--seconds", "8"],
                stdout=f, stderr=sitenet.subprocess.DEVNULL)
            samples, shown = watch(9.0)
            p.wait(30)
        result = last_json_line(out)
        after = view()
        counted = sitenet.wait_for(
            lambda: (view()["refused"] or 0) > (before["refused"] or 0), 3.0)
        return before, after, samples, shown, result, counted

    # 3. No credentials.
    i_cfg = config("intruder", "intruder", "", secured=False)
    before, after, samples, shown, result, counted = attempt("intruder_open", i_cfg)
    print(f"     intruder without credentials: {json.dumps(result)}")
    check(f"no credentials: the served policy stays v2 and no instruction of version 999 is "
          f"shown ({shown} of {samples} display samples showed 999)",
          shown == 0 and after["version"] == 2 and after["served"] == 2)
    check("no credentials: its writers never matched a site participant",
          result.get("policy_matched_max") == 0 and result.get("instruction_matched_max") == 0)
    check(f"no credentials: the policy server counts the refused participant "
          f"(refused_participants {before['refused']} -> {view()['refused']})", bool(counted))
    check("instructions kept flowing meanwhile", after["instructions"] > before["instructions"]
          + 100)

    # 4. A valid identity without publish rights: the display's.
    x_cfg = config("intruder_display", "intruder", "", identity="display")
    before, after, samples, shown, result, _ = attempt("intruder_display", x_cfg)
    print(f"     intruder with the display's identity: {json.dumps(result)}")
    refused = [str(result.get(k, "")).startswith("refused") for k in
               ("policy_writer", "instruction_writer")]
    check("display identity: the policy and instruction writers are refused", all(refused))
    check(f"display identity: the served policy stays v2 ({shown} of {samples} display "
          f"samples showed 999)", shown == 0 and after["version"] == 2)
    display_log = site.log("display")
    # As a version ("policy version 2 -> 999"), not any 999 (a log time of hh:mm:ss.999).
    check("the display's log never mentions version 999",
          re.search(r"version[^\n]*\b999\b|-> 999\b", display_log) is None)

    # 5. What crossed the cab's link.
    wire = capture.stop()
    marker = content_hash(policies[2])[:16].encode()
    intruder_marker = content_hash(policies[3])[:16].encode()
    print(f"     captured {len(wire)} bytes on the cab's link")
    check("the cab's link carried no policy text in clear (v2's and the intruder's hashes "
          "absent)", marker not in wire and b"subgoals" not in wire
          and intruder_marker not in wire)
    check("control: the capture does see clear-text status payloads (counter names)",
          b"states_sent" in wire)
    check(f"status reports security {view()['security']}", view()["security"] == "on")

    return sitenet.finish(site, failures)


if __name__ == "__main__":
    sys.exit(main())
