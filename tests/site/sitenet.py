"""Hosts as network namespaces for the site tests (docs/deployment.md, "Site tests").

The whole site lives in a private network and mount namespace of its own (the "world"), made by
re-executing the test under `unshare --net --mount`: the bridge, the hosts' namespaces and their
/run/netns bind mounts vanish with the test process, even when it is killed. Hosts are network
namespaces joined by veth pairs to a bridge, on private addresses that exist only inside the
world. Each host also has a "leak" veth carrying its default route: a participant configured
correctly sends nothing there (the way dds.network_leak checks the loopback default).
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

SKIP = 77  # ctest SKIP_RETURN_CODE
SUBNET = "10.77.0"
MARKER = "COTEACH_SITE_WORLD"


def enter_world():
    """Re-executes this script inside a private network + mount namespace (root only)."""
    if os.environ.get(MARKER) == "1":
        return
    if os.geteuid() != 0 or shutil.which("unshare") is None or shutil.which("ip") is None:
        print("site tests need root, unshare and ip (network namespaces): skipped")
        sys.exit(SKIP)
    env = dict(os.environ)
    env[MARKER] = "1"
    for k in ("ROS_DISCOVERY_SERVER", "FASTRTPS_DEFAULT_PROFILES_FILE"):
        env.pop(k, None)
    rc = subprocess.call(["unshare", "--net", "--mount", "--propagation", "private",
                          sys.executable, *sys.argv], env=env)
    sys.exit(rc)


def sh(*args, check=True):
    r = subprocess.run(list(args), capture_output=True, text=True)
    if check and r.returncode != 0:
        raise RuntimeError(f"{' '.join(args)}: {r.stderr.strip()}")
    return r.stdout


class Site:
    """The hosts (name -> address) on one bridge, and the processes started on them."""

    def __init__(self, hosts, workdir):
        self.hosts = {}
        self.workdir = workdir
        self.procs = []
        os.makedirs("/run/netns", exist_ok=True)
        sh("mount", "-t", "tmpfs", "tmpfs", "/run/netns")  # private to this mount namespace
        sh("ip", "link", "set", "lo", "up")
        sh("ip", "link", "add", "br0", "type", "bridge")
        sh("ip", "link", "set", "br0", "up")
        for i, name in enumerate(hosts, start=1):
            addr = f"{SUBNET}.{i}"
            sh("ip", "netns", "add", name)
            sh("ip", "link", "add", f"h{i}", "type", "veth", "peer", "name", f"p{i}")
            sh("ip", "link", "set", f"h{i}", "netns", name)
            sh("ip", "link", "set", f"p{i}", "master", "br0")
            sh("ip", "link", "set", f"p{i}", "up")
            self.ns(name, "ip", "link", "set", "lo", "up")
            self.ns(name, "ip", "link", "set", f"h{i}", "name", "site0")
            self.ns(name, "ip", "addr", "add", f"{addr}/24", "dev", "site0")
            self.ns(name, "ip", "link", "set", "site0", "up")
            # The leak detector: anything not for the site subnet or loopback leaves here.
            self.ns(name, "ip", "link", "add", "leak0", "type", "veth", "peer", "name", "leak1")
            for dev in ("leak0", "leak1"):
                self.ns(name, "ip", "link", "set", dev, "addrgenmode", "none")
                self.ns(name, "ip", "link", "set", dev, "up")
            self.ns(name, "ip", "addr", "add", f"10.99.{i}.1/24", "dev", "leak0")
            self.ns(name, "ip", "route", "add", "default", "dev", "leak0")
            self.hosts[name] = addr
        self.leak_before = {h: self.leak_tx(h) for h in self.hosts}

    def ns(self, host, *args, check=True):
        return sh("ip", "netns", "exec", host, *args, check=check)

    def leak_tx(self, host):
        out = self.ns(host, "ip", "-s", "link", "show", "leak0")
        lines = out.splitlines()
        for k, line in enumerate(lines):
            if line.strip().startswith("TX:"):
                return int(lines[k + 1].split()[1])
        raise RuntimeError("no TX counters for leak0 in " + host)

    def leaks(self):
        return {h: self.leak_tx(h) - self.leak_before[h] for h in self.hosts}

    def start(self, host, name, argv):
        log = open(os.path.join(self.workdir, name + ".log"), "w")
        p = subprocess.Popen(["ip", "netns", "exec", host, *argv], stdout=log,
                             stderr=subprocess.STDOUT)
        self.procs.append((name, p))
        return p

    def stop(self, p, sig=signal.SIGTERM, timeout=5.0):
        if p.poll() is None:
            p.send_signal(sig)
            try:
                p.wait(timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        return p.returncode

    def log(self, name):
        try:
            with open(os.path.join(self.workdir, name + ".log")) as f:
                return f.read()
        except OSError:
            return ""

    def close(self):
        for _, p in reversed(self.procs):
            self.stop(p, timeout=3.0)
        for h in self.hosts:
            sh("ip", "netns", "delete", h, check=False)


def service_config(path, name, host_addr, domain, servers, body, security=None, peers=None):
    """A service's configuration in site mode on its host's interface. Discovery: the
    discovery servers `servers`, or unicast to `peers`. Security: `(directory, identity)`, or
    None for `security: off` (discovery servers need it)."""
    if servers:
        discovery = f"discovery_servers: [{', '.join(servers)}]"
    else:
        discovery = f"initial_peers: [{', '.join(peers)}]"
    if security is None:
        discovery += ", security: off"
    else:
        directory, identity = security
        discovery += f", security: {{dir: {directory}, identity: {identity}}}"
    with open(path, "w") as f:
        f.write(f"name: {name}\nlog_level: info\n"
                f"network: {{domain: {domain}, mode: site, interfaces: [{host_addr}], "
                f"{discovery}}}\n" + body)


def run_test(hosts, prefix, body):
    """The frame of a site test: the private world, `hosts` as namespaces, a work directory,
    body(site, build, source, work, failures) -> exit code; always tears down, prints the
    processes' log tails when a check failed, keeps the work directory with COTEACH_SITE_KEEP."""
    enter_world()
    build, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    work = tempfile.mkdtemp(prefix=prefix)
    site = Site(hosts, work)
    failures = []
    try:
        return body(site, build, source, work, failures)
    finally:
        site.close()
        if failures:
            for name, _ in site.procs:
                print(f"--- {name}.log (tail)\n" + "\n".join(site.log(name).splitlines()[-15:]))
        if not os.environ.get("COTEACH_SITE_KEEP"):
            shutil.rmtree(work, ignore_errors=True)
        else:
            print("kept " + work)


def checker(failures):
    """check(what, ok): prints the check and records a failure."""
    def check(what, ok):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            failures.append(what)
    return check


def finish(site, failures):
    """The last check of every site test (nothing left the site), the summary, the exit code."""
    leaks = site.leaks()
    checker(failures)(f"nothing left the site (packets on the leak interfaces: {leaks})",
                      all(v == 0 for v in leaks.values()))
    print(f"{len(failures)} checks failed" if failures else "every check passed")
    return 1 if failures else 0


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def wait_for(predicate, timeout, period=0.2):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(period)
    return predicate()
