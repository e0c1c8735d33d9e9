#!/usr/bin/env python3
"""The three-host site, secured, in network namespaces (root): docs/deployment.md, "Site demo".

`server` (ingest, segmenter, trainer) trains a policy from 6 simulated expert demonstrations
and hands it over DDS to `cab` (policy server, display); `robot` runs coteach-sim with a
simulated novice who loads the truck for 3 cycles guided by the cab's instructions. Then an
intruder host without credentials tries to publish a policy (version 999) and instructions.
Prints what happened and tears everything down (nothing outlives the script's private network
and mount namespace).

Usage: site_demo.py BUILD_DIR SOURCE_DIR [OUT_DIR]   (OUT_DIR keeps configs, logs, summary)
"""
import json
import os
import shutil
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../tests/site"))
import sitenet  # noqa: E402

DOMAIN = 64
CYCLES = 3
SPEED = 4


_last_line = [0.0]


def progress(text):
    """A live line on a terminal; a log line every 10 s otherwise."""
    if sys.stdout.isatty():
        print(f"   {text}   ", end="\r", flush=True)
    elif time.monotonic() - _last_line[0] >= 10.0:
        _last_line[0] = time.monotonic()
        print(f"   {text}", flush=True)


def main():
    return sitenet.run_test(["server", "cab", "robot", "intruder"], "coteach-site-demo-", demo)


def demo(site, build, source, work, failures):
    cli = os.path.join(build, "services/cli/coteach")
    peer = os.path.join(build, "tests/coteach-site-peer")
    robot = os.path.join(source, "config/robots/excavator.yaml")
    exe = lambda d, b: os.path.join(build, "services", d, "coteach-" + b)  # noqa: E731
    peers = [site.hosts[h] for h in ("server", "cab", "robot")]
    check = sitenet.checker(failures)
    print("== hosts (network namespaces on one bridge): " +
          ", ".join(f"{h} {a}" for h, a in site.hosts.items()))

    print("== 1. the site's security files (coteach security init / issue)")
    security = os.path.join(work, "security")
    sitenet.sh(cli, "security", "init", "--out", security)
    names = ("ingest", "segmenter", "trainer", "policy_server", "display", "sim")
    for name in names:
        sitenet.sh(cli, "security", "issue", name, "--dir", security)
    print("   " + sitenet.sh(cli, "security", "check", "--dir", security).splitlines()[-1])

    def config(name, host, body):
        path = os.path.join(work, name + ".yaml")
        sitenet.service_config(path, name, site.hosts[host], DOMAIN, None, body,
                               security=(security, name), peers=peers)
        return path

    print("== 2. server: 6 simulated expert demonstrations -> ingest -> segmenter -> trainer")
    data = os.path.join(work, "data")
    sitenet.sh(cli, "--log-level", "warn", "simulate", "--demos", "6", "--seed", "1", "--out", data)
    stores = {h: os.path.join(work, "store-" + h) for h in ("server", "cab")}
    summary = os.path.join(work, "summary.yaml")
    snap = os.path.join(work, "display.json")
    t0 = time.monotonic()
    site.start("server", "ingest", [exe("ingest", "ingest"), "--config",
                                    config("ingest", "server", f"dataset_dir: {data}\n")])
    site.start("server", "segmenter", [exe("segmenter", "segmenter"), "--config",
                                       config("segmenter", "server", "")])
    site.start("server", "trainer", [exe("trainer", "trainer"), "--config",
                                     config("trainer", "server",
                                            f"model_store: {stores['server']}\n")])
    site.start("cab", "policy_server", [exe("policy_server", "policy-server"), "--config",
                                        config("policy_server", "cab",
                                               f"robot: {robot}\nmodel_store: {stores['cab']}\n")])
    site.start("cab", "display", [exe("display", "display"), "--config",
                                  config("display", "cab", f"robot: {robot}\nhttp_enabled: false\n"
                                         f"snapshot_file: {snap}\nsnapshot_period_ms: 200\n")])

    def served():
        d = sitenet.read_json(snap) or {}
        return d.get("services", {}).get("policy_server", {}).get("policy_version", 0)

    ok = sitenet.wait_for(lambda: (progress(f"waiting for the cab to serve a policy: "
                                            f"{time.monotonic() - t0:.0f} s") or served() > 0),
                          120.0, period=0.5)
    if sys.stdout.isatty():
        print()
    check(f"the cab serves policy v{served()} trained on the server, "
          f"{time.monotonic() - t0:.1f} s after the services started", bool(ok))
    if not ok:
        return sitenet.finish(site, failures)

    print(f"== 3. robot: a simulated novice loads the truck for {CYCLES} cycles, guided by the "
          "cab's instructions")
    sim = site.start("robot", "sim", [exe("sim_node", "sim"), "--config", config(
        "sim", "robot", f"robot: {robot}\noperator: novice\nnovice_display: bars\n"
                        f"novice_cycles: {CYCLES}\nsessions: 1\nspeed: {SPEED}\n"
                        f"wait_for_readers: 1\nsummary_file: {summary}\n")])
    t1 = time.monotonic()
    while sim.poll() is None and time.monotonic() - t1 < CYCLES * 150 / SPEED + 60:
        progress(f"novice working: {time.monotonic() - t1:.0f} s")
        time.sleep(1.0)
    if sys.stdout.isatty():
        print()
    done = sim.poll() == 0 and os.path.exists(summary)
    check("the novice finished its cycles", done)
    if done:
        with open(summary) as f:
            for line in f.read().splitlines()[:14]:
                print("   " + line)

    print("== 4. intruder: no credentials, publishes a valid policy (v999) and instructions")
    before = served()
    cfg = os.path.join(work, "intruder.yaml")
    sitenet.service_config(cfg, "intruder", site.hosts["intruder"], DOMAIN, None, "",
                           security=None, peers=peers)
    policy = sorted(os.listdir(stores["server"]))[-1]
    result = sitenet.sh("ip", "netns", "exec", "intruder", peer, "--config", cfg, "--policy",
                        os.path.join(stores["server"], policy), "--version", "999",
                        "--instructions", "sim1", "--seconds", "5", check=False)
    lines = [l for l in result.splitlines() if l.startswith("{")]
    report = json.loads(lines[-1]) if lines else {}
    print(f"   its writers matched {report.get('policy_matched_max')} / "
          f"{report.get('instruction_matched_max')} participants of the site")
    check(f"the cab still serves v{served()} (before the attempt: v{before})",
          served() == before and served() != 999)

    if out_dir():
        shutil.copytree(work, out_dir(), dirs_exist_ok=True)
        print(f"== configurations, logs and the novice's summary: {out_dir()}")
    print("== 5. stop everything (SIGTERM) and remove the hosts")
    return sitenet.finish(site, failures)


def out_dir():
    return os.path.abspath(sys.argv[3]) if len(sys.argv) > 3 else None


if __name__ == "__main__":
    sys.exit(main())
