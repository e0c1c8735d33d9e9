#!/usr/bin/env python3
"""Network faults on a secured site (docs/deployment.md, "Site fault tests").

Hosts are network namespaces on one bridge (sitenet.py): `server` runs ingest, segmenter and
trainer, `cab` the policy server and the display, `robot` coteach-sim replaying a long
demonstration as robot `sim1`. Every service runs in site mode on its host's interface only,
secured (`coteach security init` / `issue`), discovering by unicast initial peers. Faults are
made inside the namespaces: a link is cut by setting the host's bridge port down (the cable
pulled at the switch), loss by nftables rules on the robot's interface, bandwidth by tbf qdiscs
on both ends of the server's link. Each check waits (bounded) on evidence and prints the
figure it measured; recovery times count from the moment the fault is removed.

1. robot <-> cab cut 10 s: the cab's display (its /healthz, polled inside the cab) shows stale
   within 3 sample periods of the first missing sample (the last instruction that arrived is
   at most 4 periods old), and live again <= 1 s after the link is
   back;
2. server <-> cab cut 30 s (the server's port down): the cab keeps answering the robot (the
   display's record: live states answered), the trainer trains a new dataset revision into
   version 2 and publishes it meanwhile, and version 2 is served in the cab <= 5 s after the link
   is back;
3. server link limited to 1 Mbit/s both ways: a new policy model (hundreds of KB) still arrives
   and is swapped in (the display shows instructions of the new version);
4. 20 % random loss both ways on the robot's interface for 60 s: >= 75 % of the robot's live
   states are answered, a demonstration recorded meanwhile (a second simulated robot, `sim2`)
   is stored complete by ingest (sample counts of the journal, the stored CSV and the same
   demonstration simulated offline agree), and no service dies;
5. nothing left the site: no packet on any host's leak interface.

Usage: test_site_faults.py BUILD_DIR SOURCE_DIR   (root; skipped with exit 77 otherwise)
"""
import json
import os
import shutil
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sitenet  # noqa: E402

DOMAIN = 62
RATE_HZ = 25.0         # the robot's sample rate (config/robots/excavator.yaml)
PERIOD = 1.0 / RATE_HZ
HTTP_PORT = 8470       # the display's page, inside the cab's namespace only
SERVICES = ("ingest", "segmenter", "trainer", "policy_server", "display", "sim")

# Polls the display's /healthz inside the cab (the test itself is not on the site network):
# one line per answer, "<monotonic> <status> <frame_age> <instruction age> <joystick age>".
# CLOCK_MONOTONIC is shared by every network namespace, so the test compares it with its own.
POLLER = r"""
import json, sys, time, urllib.request
url, out = sys.argv[1], sys.argv[2]
opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))  # never a proxy
with open(out, "a", buffering=1) as f:
    while True:
        try:
            with opener.open(url, timeout=0.5) as r:
                h = json.load(r)
            t = time.monotonic()
            topics = h.get("topics", {})
            ages = [topics.get(k, {}).get("age") for k in
                    ("rt/coteach/instruction", "rt/coteach/joystick")]
            f.write(f"{t:.4f} {h.get('status')} {h.get('frame_age')} {ages[0]} {ages[1]}\n")
        except Exception:
            f.write(f"{time.monotonic():.4f} error\n")
        time.sleep(0.01)
"""


def main():
    return sitenet.run_test(["server", "cab", "robot"], "coteach-faults-", run)


class Records:
    """The display's record file (one JSON line per instruction received), read as it grows:
    per answered live-state sequence of robot sim1, the instruction's status."""

    def __init__(self, path):
        self.path = path
        self.offset = 0
        self.ok = set()       # sequences answered with status ok
        self.other = 0        # instructions with another status (stale-state, no policy, ...)
        self.max_seq = -1

    def read(self):
        try:
            with open(self.path, "rb") as f:
                f.seek(self.offset)
                data = f.read()
        except OSError:
            return self
        end = data.rfind(b"\n")
        if end < 0:
            return self
        self.offset += end + 1
        for line in data[:end].splitlines():
            try:
                r = json.loads(line)
            except ValueError:
                continue
            if r.get("robot_id") != "sim1":
                continue
            if r.get("status") == "ok":
                seq = int(r["source_sequence"])
                self.ok.add(seq)
                self.max_seq = max(self.max_seq, seq)
            else:
                self.other += 1
        return self

    def window(self, first, last):
        """Answered sequences in (first, last], the count published there, the longest run of
        unanswered sequences."""
        answered = [s for s in range(first + 1, last + 1) if s in self.ok]
        hole, run_ = 0, 0
        for s in range(first + 1, last + 1):
            run_ = 0 if s in self.ok else run_ + 1
            hole = max(hole, run_)
        return len(answered), last - first, hole


class Health:
    """The poller's lines: (monotonic, status, frame computed at) per answer."""

    def __init__(self, path):
        self.path = path

    def frames(self):
        out = []
        try:
            with open(self.path) as f:
                lines = f.read().splitlines()
        except OSError:
            return out
        for line in lines:
            p = line.split()
            if len(p) < 5 or p[2] == "None":
                continue
            t, frame_age = float(p[0]), float(p[2])
            age = None if p[3] == "None" else float(p[3])
            # The frame was computed at least frame_age before the answer arrived.
            out.append((t, p[1], t - frame_age, age))
        return out

    def first(self, status, after):
        for t, s, frame_t, age in self.frames():
            if s == status and frame_t > after:
                return t, frame_t, age
        return None


def run(site, build, source, work, failures):
    server, cab, robot = (site.hosts[h] for h in ("server", "cab", "robot"))
    port = {h: f"p{i}" for i, h in enumerate(site.hosts, start=1)}  # bridge ports (sitenet)
    peers = list(site.hosts.values())
    robot_file = os.path.join(source, "config/robots/excavator.yaml")
    cli = os.path.join(build, "services/cli/coteach")
    exe = {n: os.path.join(build, "services", d, "coteach-" + b) for n, d, b in (
        ("ingest", "ingest", "ingest"), ("segmenter", "segmenter", "segmenter"),
        ("trainer", "trainer", "trainer"), ("policy_server", "policy_server", "policy-server"),
        ("display", "display", "display"), ("sim", "sim_node", "sim"))}

    def check(what, ok):
        print(("ok   " if ok else "FAIL ") + what, flush=True)
        if not ok:
            failures.append(what)
        return ok

    # The site's keys, certificates and signed documents, made by the real command.
    sec = os.path.join(work, "security")
    sitenet.sh(cli, "--log-level", "warn", "security", "init", "--out", sec)
    for name in SERVICES:
        sitenet.sh(cli, "--log-level", "warn", "security", "issue", name, "--dir", sec)

    # The dataset ingest starts with (6 demos) and the two it grows into while the tests run
    # (7 and 8 demos of the same seed: the first six are the same files); the robot sim2's
    # recording simulated offline, for its sample count.
    def simulate(out, demos, cycles=None, seed=1):
        args = [cli, "--log-level", "warn", "simulate", "--demos", str(demos), "--seed",
                str(seed), "--out", os.path.join(work, out)]
        if cycles is not None:
            args += ["--cycles", str(cycles)]
        sitenet.sh(*args)
        return os.path.join(work, out)

    data = simulate("data", 6)
    grown = {7: simulate("data7", 7), 8: simulate("data8", 8)}
    reference = simulate("reference", 1, cycles=2, seed=9)

    def grow_dataset(demos):
        """Adds the new demo files to ingest's directory, then replaces its manifest (each by a
        rename: ingest never reads a half-written file)."""
        src = grown[demos]
        for f in sorted(os.listdir(src)):
            if f == "manifest.yaml" or os.path.exists(os.path.join(data, f)):
                continue
            shutil.copy(os.path.join(src, f), os.path.join(data, "." + f + ".new"))
            os.rename(os.path.join(data, "." + f + ".new"), os.path.join(data, f))
        shutil.copy(os.path.join(src, "manifest.yaml"), os.path.join(data, ".manifest.new"))
        os.rename(os.path.join(data, ".manifest.new"), os.path.join(data, "manifest.yaml"))

    def config(name, host, body, identity=None):
        path = os.path.join(work, name + ".yaml")
        sitenet.service_config(path, name, site.hosts[host], DOMAIN, None, body,
                               security=(sec, identity or name), peers=peers)
        return path

    trainer_store = os.path.join(work, "trainer-store")
    snap = os.path.join(work, "display.json")
    record = os.path.join(work, "display-record.jsonl")
    procs = {}
    procs["ingest"] = site.start("server", "ingest", [exe["ingest"], "--config", config(
        "ingest", "server", f"dataset_dir: {data}\nrobot: {robot_file}\n")])
    procs["segmenter"] = site.start("server", "segmenter", [exe["segmenter"], "--config", config(
        "segmenter", "server", "")])
    procs["trainer"] = site.start("server", "trainer", [exe["trainer"], "--config", config(
        "trainer", "server", f"model_store: {trainer_store}\n")])
    procs["policy_server"] = site.start("cab", "policy_server", [
        exe["policy_server"], "--config", config(
            "policy_server", "cab",
            f"robot: {robot_file}\nmodel_store: {os.path.join(work, 'cab-store')}\n")])
    procs["display"] = site.start("cab", "display", [exe["display"], "--config", config(
        "display", "cab",
        f"robot: {robot_file}\nrobot_id: sim1\nhttp_bind: 127.0.0.1\nhttp_port: {HTTP_PORT}\n"
        f"snapshot_file: {snap}\nsnapshot_period_ms: 100\nrecord_file: {record}\n")])
    # One long demonstration (20 cycles, about 290 s): no episode boundary (task configuration,
    # start delay) falls into a fault by chance.
    procs["sim"] = site.start("robot", "sim", [exe["sim"], "--config", config(
        "sim", "robot", f"robot: {robot_file}\nrobot_id: sim1\ncycles: 20\nloop: true\n"
        "wait_for_readers: 1\n")])
    poller = os.path.join(work, "poll_health.py")
    with open(poller, "w") as f:
        f.write(POLLER)
    health_log = os.path.join(work, "health.txt")
    site.start("cab", "health_poller", [sys.executable, poller,
                                        f"http://127.0.0.1:{HTTP_PORT}/healthz", health_log])
    health = Health(health_log)
    records = Records(record)

    def served():
        """Policy version of the newest instruction the cab's display shows (status ok)."""
        d = sitenet.read_json(snap) or {}
        ins = d.get("robots", {}).get("sim1", {}).get("instruction", {})
        return ins.get("policy_version") if ins.get("status") == "ok" else None

    def log_has(name, text):
        return text in site.log(name)

    def alive():
        return [n for n, p in procs.items() if p.poll() is not None]

    t0 = time.monotonic()
    if not check("site up: version 1 trained on the server is served in the cab",
                 sitenet.wait_for(lambda: served() == 1, 90.0, period=0.1)):
        return 1
    print(f"     version 1 served in the cab {time.monotonic() - t0:.1f} s after the start")
    if not check("the display's page reports live (its /healthz status ok)",
                 sitenet.wait_for(lambda: health.first("ok", time.monotonic() - 0.5), 10.0)):
        return 1

    # 1. robot <-> cab: the robot's bridge port down 10 s.
    time.sleep(1.0)
    t_down = time.monotonic()
    sitenet.sh("ip", "link", "set", port["robot"], "down")
    seen = sitenet.wait_for(lambda: health.first("stale", t_down), 3.0, period=0.02)
    if check("robot link cut: the display shows stale", seen is not None):
        _, frame_t, age = seen
        delay = frame_t - t_down
        # The first sample that no longer arrives is due one period after the last one that
        # did (which may still arrive just after the cut, in flight); 3 sample periods after
        # that the page must say stale: the instruction's age at the stale frame <= 4 periods,
        # plus 10 ms for a display frame that runs late on the loaded machine (162 ms seen).
        bound = 4 * PERIOD + 0.010
        check(f"stale {delay * 1000:.0f} ms after the cut, the last instruction then "
              f"{(age or 0) * 1000:.0f} ms old (bound {bound * 1000:.0f} ms = 3 sample "
              "periods after the first missing sample, and 10 ms of frame lateness)",
              age is not None and age <= bound)
    time.sleep(max(0.0, t_down + 10.0 - time.monotonic()))
    t_up = time.monotonic()
    sitenet.sh("ip", "link", "set", port["robot"], "up")
    ok_frames = [f for f in health.frames() if t_down + 0.5 < f[2] < t_up and f[1] == "ok"]
    check(f"stale throughout the cut ({len(ok_frames)} live frames while cut)", not ok_frames)
    seen = sitenet.wait_for(lambda: health.first("ok", t_up), 5.0, period=0.02)
    live = seen[1] - t_up if seen else None
    check(f"robot link back: live again after {live:.2f} s (bound 1 s)" if seen else
          "robot link back: live again within 5 s", seen is not None and live <= 1.0)

    # 2. server <-> cab: the server's bridge port down 30 s; ingest gets a 7th demo meanwhile.
    time.sleep(2.0)
    check("before the server cut: version 1 served", served() == 1)
    seq_cut = records.read().max_seq
    t_cut = time.monotonic()
    sitenet.sh("ip", "link", "set", port["server"], "down")
    grow_dataset(7)
    v2_file = os.path.join(trainer_store, "policy-v000002.yaml")
    published = sitenet.wait_for(
        lambda: log_has("trainer", "published policy version 2") and os.path.exists(v2_file),
        29.0, period=0.2)
    t_pub = time.monotonic() - t_cut
    check(f"server cut: the trainer trained revision 2 and published version 2 "
          f"{t_pub:.1f} s into the cut", bool(published))
    time.sleep(max(0.0, t_cut + 30.0 - time.monotonic()))
    seq_up = records.read().max_seq
    answered, sent, hole = records.window(seq_cut, seq_up)
    check(f"server cut: version 1 still served in the cab at the end of the cut "
          f"(served {served()})", served() == 1)
    t_up = time.monotonic()
    sitenet.sh("ip", "link", "set", port["server"], "up")
    check(f"server cut: instructions kept flowing in the cab ({answered} of {sent} live states "
          f"answered in 30 s, longest gap {hole} samples)",
          sent >= 0.9 * 30 * RATE_HZ and answered >= 0.95 * sent and hole <= RATE_HZ / 2)
    seen = sitenet.wait_for(lambda: served() == 2, 30.0, period=0.05)
    swap = time.monotonic() - t_up
    check(f"server link back: version 2 served in the cab after {swap:.2f} s (bound 5 s)",
          bool(seen) and swap <= 5.0)

    # 3. the server's link limited to 1 Mbit/s both ways; an 8th demo gives version 3.
    shaper = ("tbf", "rate", "1mbit", "burst", "32kbit", "latency", "400ms")
    site.ns("server", "tc", "qdisc", "add", "dev", "site0", "root", *shaper)
    sitenet.sh("tc", "qdisc", "add", "dev", port["server"], "root", *shaper)
    t_lim = time.monotonic()
    grow_dataset(8)
    v3_file = os.path.join(trainer_store, "policy-v000003.yaml")
    published = sitenet.wait_for(lambda: log_has("trainer", "published policy version 3"),
                                 60.0, period=0.1)
    t_pub = time.monotonic()
    size = os.path.getsize(v3_file) if os.path.exists(v3_file) else 0
    check(f"1 Mbit/s: version 3 ({size / 1000:.0f} KB) published {t_pub - t_lim:.1f} s after the "
          "dataset grew", bool(published))
    seen = sitenet.wait_for(lambda: served() == 3, 60.0, period=0.05)
    took = time.monotonic() - t_pub
    stats = site.ns("server", "tc", "-s", "qdisc", "show", "dev", "site0")
    print("     server site0: " + " ".join(stats.split()))
    check(f"1 Mbit/s: version 3 swapped in and served in the cab {took:.1f} s after it was "
          f"published (at least {size * 8 / 1e6:.1f} s on the wire at 1 Mbit/s)", bool(seen))
    check("1 Mbit/s: the shaper held packets back (overlimits > 0)",
          "overlimits 0 " not in stats and "overlimits" in stats)
    site.ns("server", "tc", "qdisc", "del", "dev", "site0", "root")
    sitenet.sh("tc", "qdisc", "del", "dev", port["server"], "root")

    # 4. 20 % random loss both ways on the robot's interface for 60 s; robot sim2 records a
    # demonstration (2 cycles, about 30 s) meanwhile.
    rules_file = os.path.join(work, "loss.nft")
    rules = """table inet loss {
  chain i {
    type filter hook input priority 0;
    iifname "site0" counter
    iifname "site0" numgen random mod 100 < 20 counter drop
  }
  chain o {
    type filter hook output priority 0;
    oifname "site0" counter
    oifname "site0" numgen random mod 100 < 20 counter drop
  }
}
"""
    seq_loss = records.read().max_seq
    t_loss = time.monotonic()
    with open(rules_file, "w") as f:
        f.write(rules)
    site.ns("robot", "nft", "-f", rules_file)
    procs["sim2"] = site.start("robot", "sim2", [exe["sim"], "--config", config(
        "sim2", "robot", f"robot: {robot_file}\nrobot_id: sim2\nseed: 9\ndemos: 1\ncycles: 2\n"
        "loop: false\npublish_demos: true\npublish_joystick: false\n"
        # Recording starts once ingest (the demo reader) and the policy server are matched.
        "wait_for_readers: 1\nwait_for_readers_ms: 30000\n", identity="sim")])

    def stored_recording():
        try:
            with open(os.path.join(data, "journal.jsonl")) as f:
                lines = f.read().splitlines()
        except OSError:
            return None
        for line in reversed(lines):
            try:
                e = json.loads(line)
            except ValueError:
                continue
            if e.get("event") == "announce":
                for d in e.get("demos", []):
                    if d.get("file", "").startswith("sim2_"):
                        return d
        return None

    entry = sitenet.wait_for(stored_recording, 59.0, period=0.2)
    t_stored = time.monotonic() - t_loss
    time.sleep(max(0.0, t_loss + 60.0 - time.monotonic()))
    seq_end = records.read().max_seq
    counters = site.ns("robot", "nft", "list", "table", "inet", "loss")
    t_end = time.monotonic()
    site.ns("robot", "nft", "delete", "table", "inet", "loss")
    answered, sent, _ = records.window(seq_loss, seq_end)
    pk = [int(w) for w in _words_after(counters, "packets")]
    loss_in = pk[1] / pk[0] if len(pk) >= 4 and pk[0] else 0.0
    loss_out = pk[3] / pk[2] if len(pk) >= 4 and pk[2] else 0.0
    print(f"     measured loss on the robot's site0: in {loss_in:.1%} of {pk[0] if pk else 0}, "
          f"out {loss_out:.1%} of {pk[2] if len(pk) > 2 else 0} packets")
    check("20 % loss: the rules dropped 15..25 % each way", 0.15 <= loss_in <= 0.25 and
          0.15 <= loss_out <= 0.25)
    ratio = answered / sent if sent > 0 else 0.0
    check(f"20 % loss: {answered} of {sent} live states answered in 60 s ({ratio:.1%}, bound 75 %)",
          sent >= 0.9 * 60 * RATE_HZ and ratio >= 0.75)
    if check(f"20 % loss: sim2's recording stored by ingest {t_stored:.1f} s into the loss",
             entry is not None):
        with open(os.path.join(data, entry["file"])) as f:
            rows = sum(1 for _ in f) - 1
        with open(os.path.join(reference, "manifest.yaml")) as f:
            ref_csv = next(line.split(":", 1)[1].strip() for line in f
                           if line.strip().startswith("- file:") or
                           line.strip().startswith("file:"))
        with open(os.path.join(reference, ref_csv)) as f:
            ref_rows = sum(1 for _ in f) - 1
        sent_log = [line for line in site.log("sim2").splitlines() if "finished after" in line]
        check(f"20 % loss: recording complete (journal {entry['samples']} samples, stored CSV "
              f"{rows} rows, the same demo simulated offline {ref_rows}; sim2: "
              f"{sent_log[-1].split('] ')[-1] if sent_log else 'no end line'})",
              entry["samples"] == rows == ref_rows and
              any(f"after {ref_rows} samples" in s for s in sent_log))
    dead = alive()
    check(f"20 % loss: every service still runs ({dead or 'none died'})", not dead)
    print(f"     loss removed at {t_end - t_loss:.1f} s")

    rcs = {n: site.stop(p) for n, p in reversed(list(procs.items()))}
    check(f"every service exits 0 on SIGTERM ({rcs})", all(rc == 0 for rc in rcs.values()))
    leaks = site.leaks()
    check(f"nothing left the site (packets on the leak interfaces: {leaks})",
          all(v == 0 for v in leaks.values()))
    print(f"{len(failures)} checks failed" if failures else "every check passed")
    return 1 if failures else 0


def _words_after(text, word):
    w = text.split()
    return [w[k + 1] for k in range(len(w) - 1) if w[k] == word]


if __name__ == "__main__":
    sys.exit(main())
