#!/usr/bin/env python3
"""Site bench: live state -> instruction round trip across hosts, with and without DDS security,
and hot swap from the trainer's host to the first instruction in the cab.

Hosts are network namespaces on one bridge (tests/site/sitenet.py; root): `cab` runs the
policy server, `robot` a peer playing a demonstration as the robot (coteach-site-peer
--states), `server` a peer handing over policies with the trainer's identity (--once). Both
runs use unicast discovery over the hosts' addresses; the secured run uses a site made by
`coteach security init` / `issue`. Prints a table and, with --json FILE, the figures.

Usage: bench_site.py BUILD_DIR SOURCE_DIR [--samples N] [--rate HZ] [--swaps K] [--json FILE]
Targets (docs/performance.md): security's p99 overhead <= 1.5x; hot swap across hosts < 100 ms.
"""
import argparse
import json
import os
import shutil
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../tests/site"))
import sitenet  # noqa: E402

DOMAIN = 63


def last_json(path):
    with open(path) as f:
        lines = [l for l in f.read().splitlines() if l.startswith("{")]
    return json.loads(lines[-1]) if lines else {}


def main():
    sitenet.enter_world()
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("source")
    ap.add_argument("--samples", type=int, default=1500)
    ap.add_argument("--rate", type=float, default=50.0)
    ap.add_argument("--swaps", type=int, default=5)
    ap.add_argument("--json")
    ap.add_argument("--keep", action="store_true", help="keep the work directory (logs)")
    a = ap.parse_args()
    build, source = os.path.abspath(a.build), os.path.abspath(a.source)
    work = tempfile.mkdtemp(prefix="coteach-bench-site-")
    site = sitenet.Site(["server", "cab", "robot"], work)
    try:
        results = bench(site, build, source, work, a)
    finally:
        site.close()
        if a.keep:
            print("kept " + work)
        else:
            shutil.rmtree(work, ignore_errors=True)
    print(f"{'security':9} {'answered':>9} {'p50 [us]':>9} {'p99 [us]':>9} {'max [us]':>9} "
          f"{'hot swap p50 / max [ms]':>24}")
    for mode in ("off", "on"):
        r = results[mode]
        rt, hs = r["round_trip"], r["hot_swap_ms"]
        print(f"{mode:9} {rt['answered']:>5}/{rt['sent']:<3} {rt['rtt_us']['p50']:>9.0f} "
              f"{rt['rtt_us']['p99']:>9.0f} {rt['rtt_us']['max']:>9.0f} "
              f"{median(hs):>12.1f} / {max(hs) if hs else float('nan'):.1f}")
    ratio = results["on"]["round_trip"]["rtt_us"]["p99"] / max(
        1.0, results["off"]["round_trip"]["rtt_us"]["p99"])
    print(f"security's p99 overhead: {ratio:.2f}x (target <= 1.5x); hot swap across hosts, "
          f"secured, worst of {len(results['on']['hot_swap_ms'])}: "
          f"{max(results['on']['hot_swap_ms'] or [float('nan')]):.1f} ms (target < 100 ms)")
    results["p99_ratio"] = ratio
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)
    ok = all(results[m]["round_trip"]["answered"] > 0 and results[m]["hot_swap_ms"]
             for m in ("off", "on"))
    return 0 if ok else 1


def median(v):
    v = sorted(v)
    return v[len(v) // 2] if v else float("nan")


def bench(site, build, source, work, a):
    cli = os.path.join(build, "services/cli/coteach")
    peer = os.path.join(build, "tests/coteach-site-peer")
    server_exe = os.path.join(build, "services/policy_server/coteach-policy-server")
    robot_file = os.path.join(source, "config/robots/excavator.yaml")
    peers = list(site.hosts.values())
    security = os.path.join(work, "security")
    sitenet.sh(cli, "security", "init", "--out", security)
    for name in ("trainer", "policy_server", "sim"):
        sitenet.sh(cli, "security", "issue", name, "--dir", security)
    data = os.path.join(work, "data")
    sitenet.sh(cli, "--log-level", "warn", "simulate", "--demos", "6", "--seed", "1", "--out",
               data)
    policy = os.path.join(work, "policy.yaml")
    sitenet.sh(cli, "--log-level", "warn", "train", os.path.join(data, "manifest.yaml"), "--out",
               policy)
    manifest = os.path.join(data, "manifest.yaml")
    results = {}
    for mode in ("off", "on"):
        def config(name, host, body="", identity=None):
            path = os.path.join(work, f"{name}-{mode}.yaml")
            sec = (security, identity or name) if mode == "on" else None
            sitenet.service_config(path, name, site.hosts[host], DOMAIN, None, body,
                                   security=sec, peers=peers)
            return path

        store = os.path.join(work, f"store-{mode}")
        os.makedirs(store)
        shutil.copy(policy, os.path.join(store, "policy-v000001.yaml"))
        ps = site.start("cab", f"policy_server-{mode}", [
            server_exe, "--config", config("policy_server", "cab",
                                           f"robot: {robot_file}\nmodel_store: {store}\n")])
        robot_cfg = config("sim", "robot")
        print(f"security {mode}: round trip over {a.samples} states at {a.rate:g} Hz ...",
              flush=True)
        out = os.path.join(work, f"rtt-{mode}.json")
        with open(out, "w") as f:
            sitenet.subprocess.run(["ip", "netns", "exec", "robot", peer, "--config", robot_cfg,
                                    "--states", manifest, "--robot-id", "bench1", "--samples",
                                    str(a.samples), "--rate", str(a.rate)], stdout=f,
                                   stderr=sitenet.subprocess.DEVNULL, timeout=600)
        round_trip = last_json(out)
        print(f"security {mode}: {a.swaps} hot swaps ...", flush=True)
        swaps = []
        out = os.path.join(work, f"swap-{mode}.json")
        with open(out, "w") as f:
            robot = sitenet.subprocess.Popen(
                ["ip", "netns", "exec", "robot", peer, "--config", robot_cfg, "--states",
                 manifest, "--robot-id", "swap1", "--samples", str(int(25 * (6 + 5 * a.swaps))),
                 "--rate", "25"], stdout=f, stderr=sitenet.subprocess.DEVNULL)
            time.sleep(4.0)
            handovers = []
            for k in range(a.swaps):
                h = os.path.join(work, f"handover-{mode}-{k}.json")
                with open(h, "w") as hf:
                    sitenet.subprocess.run(
                        ["ip", "netns", "exec", "server", peer, "--config",
                         config("trainer", "server"), "--policy", policy, "--version",
                         str(k + 2), "--once"], stdout=hf, stderr=sitenet.subprocess.DEVNULL,
                        timeout=120)
                handovers.append(last_json(h))
                time.sleep(2.0)
            robot.wait(600)
        seen = last_json(out).get("first_seen", {})
        for k, h in enumerate(handovers):
            t = seen.get(str(k + 2))
            if t is not None and "written_at" in h:
                swaps.append(1000.0 * (t - h["written_at"]))
        site.stop(ps)
        results[mode] = {"round_trip": round_trip, "hot_swap_ms": swaps}
    return results


if __name__ == "__main__":
    sys.exit(main())
