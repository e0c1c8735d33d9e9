#!/usr/bin/env python3
"""Site deployment across hosts: two redundant discovery servers (docs/deployment.md).

Hosts are network namespaces on one bridge (sitenet.py): `server` runs two Fast DDS discovery
servers (ids 0 and 1), `cab` the policy server and the display, `robot` coteach-sim replaying
demonstrations as the robot. Every service runs in site mode on its host's interface only, with
both discovery servers. Checked, each with a bounded wait on evidence (the display's snapshot
file: the instructions it received):

1. the site comes up: the display in the cab shows instructions answered for the robot;
2. discovery server 0 killed: a display started afterwards still joins and gets instructions;
3. both killed: the running stream keeps flowing (instructions keep arriving for 5 s);
4. both restarted: a restarted policy server rejoins and answers again;
5. nothing left the site: no packet on any host's leak interface.

Usage: test_site_discovery.py BUILD_DIR SOURCE_DIR   (root; skipped with exit 77 otherwise)
"""
import os
import shutil
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sitenet  # noqa: E402

DOMAIN = 61
PORTS = (11811, 11812)


def main():
    ds = shutil.which("fast-discovery-server")
    if ds is None:
        print("fast-discovery-server not found (package fastdds-tools)")
        return 1
    return sitenet.run_test(["server", "cab", "robot"], "coteach-site-",
                            lambda site, build, source, work, failures:
                            run(site, build, source, ds, work, failures))


def run(site, build, source, ds, work, failures):
    server = site.hosts["server"]
    servers = [f"{server}:{p}" for p in PORTS]
    robot_file = os.path.join(source, "config/robots/excavator.yaml")
    cli = os.path.join(build, "services/cli/coteach")
    exe = {n: os.path.join(build, "services", d, "coteach-" + b) for n, d, b in (
        ("policy_server", "policy_server", "policy-server"), ("display", "display", "display"),
        ("sim", "sim_node", "sim"))}

    # A trained policy in the cab's store (the trainer's part is the pipeline tests' concern).
    store = os.path.join(work, "store")
    os.makedirs(store)
    sitenet.sh(cli, "--log-level", "warn", "simulate", "--demos", "6", "--seed", "1", "--out",
               os.path.join(work, "train"))
    sitenet.sh(cli, "--log-level", "warn", "train", os.path.join(work, "train/manifest.yaml"),
               "--out", os.path.join(store, "policy-v000001.yaml"))

    def config(name, host, body):
        path = os.path.join(work, name + ".yaml")
        sitenet.service_config(path, name, site.hosts[host], DOMAIN, servers, body)
        return path

    def discovery(k):
        return site.start("server", f"ds{k}", [ds, "-i", str(k), "-l", server, "-p",
                                               str(PORTS[k])])

    def display(name):
        snap = os.path.join(work, name + ".json")
        cfg = config(name, "cab", f"robot: {robot_file}\nhttp_enabled: false\n"
                                  f"snapshot_file: {snap}\nsnapshot_period_ms: 100\n")
        return site.start("cab", name, [exe["display"], "--config", cfg]), snap

    def answered(snap):
        """Instructions the display received for the robot with status ok, or 0."""
        d = sitenet.read_json(snap) or {}
        r = d.get("robots", {}).get("sim1", {})
        ok = r.get("instruction", {}).get("status") == "ok"
        return r.get("instructions", 0) if ok else 0

    check = sitenet.checker(failures)

    ds_procs = [discovery(0), discovery(1)]
    ps_cfg = config("policy_server", "cab", f"robot: {robot_file}\nmodel_store: {store}\n")
    ps = site.start("cab", "policy_server", [exe["policy_server"], "--config", ps_cfg])
    _, snap1 = display("display")
    sim_cfg = config("sim", "robot", f"robot: {robot_file}\ncycles: 3\nloop: true\n")
    site.start("robot", "sim", [exe["sim"], "--config", sim_cfg])

    t0 = time.monotonic()
    check("site up: the cab's display shows instructions for the robot",
          sitenet.wait_for(lambda: answered(snap1) > 0, 30.0))
    print(f"     first instruction in the cab after {time.monotonic() - t0:.1f} s")

    site.stop(ds_procs[0], sig=signal.SIGINT)
    _, snap2 = display("display_late")
    t1 = time.monotonic()
    check("discovery server 0 down: a display started afterwards joins and gets instructions",
          sitenet.wait_for(lambda: answered(snap2) > 0, 20.0))
    print(f"     joined through server 1 after {time.monotonic() - t1:.1f} s")

    site.stop(ds_procs[1], sig=signal.SIGINT)
    before = answered(snap1)
    time.sleep(5.0)
    after = answered(snap1)
    check(f"both discovery servers down: the stream keeps flowing ({after - before} "
          "instructions in 5 s)", before > 0 and after - before >= 50)

    ds_procs = [discovery(0), discovery(1)]
    rc = site.stop(ps)
    check(f"policy server stopped on SIGTERM with exit code {rc}", rc == 0)
    time.sleep(1.0)  # the display's last instruction goes stale
    ps = site.start("cab", "policy_server_2", [exe["policy_server"], "--config", ps_cfg])
    mark = answered(snap1)
    t2 = time.monotonic()
    check("discovery servers restarted: a restarted policy server rejoins and answers",
          sitenet.wait_for(lambda: answered(snap1) > mark + 25, 30.0))
    print(f"     answering again after {time.monotonic() - t2:.1f} s")

    return sitenet.finish(site, failures)


if __name__ == "__main__":
    sys.exit(main())
