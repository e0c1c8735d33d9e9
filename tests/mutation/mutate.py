#!/usr/bin/env python3
"""Mutation check of the core (docs/testing.md, "Mutation check").

Applies each one-line mutant of tests/mutation/mutants.txt, one at a time, to a scratch copy of
the source tree, rebuilds it incrementally and runs the tests; a mutant is *killed* when a test
fails (or times out), *survived* when every test passes. The working tree is never touched.

Scopes:
  full  the whole tree; the unit tier (`ctest -L unit`), the core's own test executables first
        so that most mutants die in seconds.
  core  only common/core and the tests/unit/test_core_*.cpp executables (a small project built
        in the scratch directory): fast enough for the fixed subset in the normal suite.

Exit status: 0 when the share of killed mutants reaches --min-score, 1 when it does not, 2 when
the mutant list is broken (a FIND text that no longer occurs exactly once) or the unmutated
tree fails its own tests or does not build.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]  # the tree to mutate; --tree replaces it
MUTANTS = Path(__file__).resolve().parent / "mutants.txt"
TEST_TIMEOUT = 300  # [s] per test executable / ctest test; a mutant that hangs is killed


class Mutant:
    def __init__(self, name, file, find, replace, source_line):
        self.name, self.file, self.find, self.replace = name, file, find, replace
        self.source_line = source_line  # line of mutants.txt
        self.line = 0  # line of `file` the edit hits

    def apply(self, text):
        return text.replace(self.find, self.replace, 1)


def parse_mutants(path):
    mutants, errors = [], []
    for n, raw in enumerate(path.read_text().splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split(None, 2)
        if len(parts) != 3 or not parts[2].startswith("s@") or not parts[2].endswith("@"):
            errors.append(f"{path}:{n}: expected 'NAME FILE s@FIND@REPLACE@'")
            continue
        edit = parts[2][2:-1].split("@")
        if len(edit) != 2 or not edit[0] or edit[0] == edit[1]:
            errors.append(f"{path}:{n}: the edit must be s@FIND@REPLACE@ with '@' only as "
                          "delimiter and REPLACE different from FIND")
            continue
        mutants.append(Mutant(parts[0], parts[1], edit[0], edit[1], n))
    names = [m.name for m in mutants]
    for name in sorted({x for x in names if names.count(x) > 1}):
        errors.append(f"{path}: mutant name '{name}' is used more than once")
    return mutants, errors


def locate(mutants, root):
    """Sets each mutant's line; returns the errors of edits that do not match exactly once."""
    errors = []
    for m in mutants:
        path = root / m.file
        if not path.is_file():
            errors.append(f"{MUTANTS}:{m.source_line}: {m.name}: no file {m.file}")
            continue
        text = path.read_text()
        count = text.count(m.find)
        if count != 1:
            errors.append(f"{MUTANTS}:{m.source_line}: {m.name}: the FIND text occurs {count} "
                          f"times in {m.file}, expected exactly once: {m.find!r}")
            continue
        m.line = text[: text.index(m.find)].count("\n") + 1
    return errors


def run(cmd, cwd, log, timeout=None, env=None):
    """Runs cmd, appending its output to log; returns (exit status, output). 124 on timeout."""
    start = time.monotonic()
    try:
        p = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True, timeout=timeout)
        out, status = p.stdout, p.returncode
    except subprocess.TimeoutExpired as e:
        out = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        out += f"\n[timeout after {timeout} s]\n"
        status = 124
    with open(log, "a") as f:
        f.write(f"$ {' '.join(map(str, cmd))}  ({time.monotonic() - start:.1f} s, exit {status})\n")
        f.write(out)
    return status, out


def source_files(root):
    """Files of the tree: git's tracked and untracked-not-ignored files, else a walk."""
    try:
        out = subprocess.run(["git", "-C", str(root), "ls-files", "-z", "-co",
                              "--exclude-standard"], check=True, stdout=subprocess.PIPE).stdout
        files = [f for f in out.decode().split("\0") if f]
    except (OSError, subprocess.CalledProcessError):
        files = []
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = [d for d in dirnames if d not in (".git", "build", "node_modules")
                           and not d.startswith("build")]
            files += [str(Path(dirpath, f).relative_to(root)) for f in filenames]
    return [f for f in files if (root / f).is_file() and "node_modules/" not in f
            and not f.startswith("build/") and f != "mutation.log"]


def sync(root, files, dest):
    """Copies files to dest, writing only those whose content differs (keeps mtimes, so the
    scratch build stays incremental across runs)."""
    for rel in files:
        src, dst = root / rel, dest / rel
        data = src.read_bytes()
        if dst.is_file() and dst.read_bytes() == data:
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_bytes(data)
        shutil.copymode(src, dst)


CORE_PROJECT = """\
# Generated by tests/mutation/mutate.py (scope core): the core library and its unit tests only.
cmake_minimum_required(VERSION 3.25)
project(coteach_core_mutation LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
add_subdirectory(common/core)
file(GLOB core_tests ${CMAKE_CURRENT_SOURCE_DIR}/tests/unit/test_core_*.cpp)
foreach(src IN LISTS core_tests)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE coteach_core GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE COTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    COTEACH_BINARY_DIR="${PROJECT_BINARY_DIR}")
endforeach()
"""


def unit_targets(src):
    """Executables of the unit tier: tests/unit/test_*.cpp plus every gtest_discover_tests
    target labelled unit in the tests' CMakeLists files."""
    names = {p.stem for p in (src / "tests" / "unit").glob("test_*.cpp")}
    for cm in (src / "tests").rglob("CMakeLists.txt"):
        text = cm.read_text()
        for m in re.finditer(r"gtest_discover_tests\((\w+)([^)]*)\)", text, re.S):
            if re.search(r"LABELS\s+unit\b", m.group(2)):
                names.add(m.group(1))
    return sorted(names)


class Scratch:
    def __init__(self, args):
        self.args = args
        self.dir = Path(args.scratch) if args.scratch else Path(
            tempfile.mkdtemp(prefix="coteach-mutation-"))
        self.dir.mkdir(parents=True, exist_ok=True)
        self.log = self.dir / "mutation.log"
        # The tree at the scratch root and its build in build/, the layout of a checkout: with
        # CCACHE_BASEDIR set to the root, unmutated files hash as in a checkout's build/ that
        # was compiled with CCACHE_BASEDIR set to the checkout (the first build is then cheap).
        self.src = self.dir
        self.build = self.dir / "build"
        self.env = dict(os.environ)
        self.env["CCACHE_BASEDIR"] = str(self.dir)
        self.env.pop("ROS_DISCOVERY_SERVER", None)
        self.env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)

    def prepare(self):
        files = source_files(ROOT)
        if self.args.scope == "core":
            files = [f for f in files if f.startswith("common/core/")
                     or re.fullmatch(r"tests/unit/(test_core_\w+\.cpp|core_fixtures\.hpp)", f)]
        self.src.mkdir(parents=True, exist_ok=True)
        sync(ROOT, files, self.src)
        top = self.src / "CMakeLists.txt"
        if self.args.scope == "core" and (not top.is_file() or top.read_text() != CORE_PROJECT):
            top.write_text(CORE_PROJECT)
        if not (self.build / "build.ninja").is_file():
            cmd = ["cmake", "-S", str(self.src), "-B", str(self.build), "-G", "Ninja",
                   f"-DCMAKE_BUILD_TYPE={self.args.build_type}"]
            if self.args.scope == "full":
                cmd.append("-DCOTEACH_BUILD_BENCH=OFF")
            if self.args.opt:
                cmd.append(f"-DCMAKE_CXX_FLAGS_{self.args.build_type.upper()}="
                           f"{self.args.opt} -DNDEBUG")
            if shutil.which("ccache"):
                cmd.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
            status, out = run(cmd, self.dir, self.log, env=self.env)
            if status != 0:
                sys.exit(f"configure of the scratch tree failed (see {self.log})")
        if self.args.scope == "core":
            self.targets = sorted(p.stem for p in (self.src / "tests" / "unit").glob(
                f"{self.args.core_tests}.cpp"))
            if not self.targets:
                sys.exit(f"no test executable matches --core-tests {self.args.core_tests}")
        else:
            self.targets = unit_targets(self.src)
        self.core_tests = [t for t in self.targets if t.startswith("test_core_")]

    def build_targets(self):
        status, out = run(["cmake", "--build", str(self.build), "-j", str(self.args.jobs),
                           "--target", *self.targets], self.dir, self.log, env=self.env)
        return status == 0

    def executable(self, name):
        for candidate in (self.build / "tests" / name, self.build / name):
            if candidate.is_file():
                return candidate
        hits = list(self.build.rglob(name))
        return hits[0] if hits else None

    def test(self):
        """Runs the tests; returns None when all pass, else what failed."""
        # The core's own executables first: most mutants fail there within seconds. With
        # --all-tests every one runs and every failing test is reported (which tests kill what).
        failures = []
        for name in self.core_tests:
            exe = self.executable(name)
            if exe is None:
                return f"{name} (not built)"
            status, out = run([str(exe), "--gtest_brief=1"], self.build, self.log,
                              timeout=TEST_TIMEOUT, env=self.env)
            if status != 0:
                failed = sorted(set(re.findall(r"\[  FAILED  \] (\S+\.\S+?)(?:,| \(|$)",
                                               out, re.M)))
                failures += failed or [f"{name} (exit {status})"]
                if not self.args.all_tests:
                    return failures[0]
        if failures:
            return " ".join(failures)
        if self.args.scope == "core":
            return None
        status, out = run(["ctest", "-L", "unit", "-j", str(self.args.jobs), "--timeout",
                           str(TEST_TIMEOUT), "--stop-on-failure", "--output-on-failure"],
                          self.build, self.log, env=self.env)
        if status == 0:
            return None
        failed = re.findall(r"^\s*\d+ - (\S+) \(", out, re.M)
        return failed[0] if failed else f"ctest -L unit (exit {status})"


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scope", choices=["full", "core"], default="full")
    ap.add_argument("--only", help="comma-separated mutant names (default: all in scope)")
    ap.add_argument("--list", action="store_true", help="check the list, print it and stop")
    ap.add_argument("--scratch", help="scratch directory (kept; reused incrementally); "
                    "default: a new directory under $TMPDIR, removed afterwards")
    ap.add_argument("--build-type", default="Release")
    ap.add_argument("--opt", help="optimisation flags of the scratch build, e.g. -O1 "
                    "(default: the build type's)")
    ap.add_argument("--core-tests", default="test_core_*",
                    help="scope core: the tests/unit executables to build and run (a glob)")
    ap.add_argument("--all-tests", action="store_true",
                    help="run every core test executable on each mutant and report every "
                    "failing test (default: stop at the first)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--min-score", type=float, default=90.0,
                    help="percentage of killed mutants below which the exit status is 1")
    ap.add_argument("--json", help="write the results to this file")
    ap.add_argument("--tree", help="source tree to copy and mutate (default: this checkout), "
                    "e.g. another branch's worktree to score its tests")
    args = ap.parse_args()
    global ROOT
    if args.tree:
        ROOT = Path(args.tree).resolve()

    mutants, errors = parse_mutants(MUTANTS)
    errors += locate(mutants, ROOT)
    if errors:
        print("\n".join(errors), file=sys.stderr)
        print(f"mutant list broken: {len(errors)} problem(s); fix {MUTANTS}", file=sys.stderr)
        return 2
    if args.only:
        wanted = args.only.split(",")
        unknown = [w for w in wanted if w not in {m.name for m in mutants}]
        if unknown:
            print(f"unknown mutant(s): {', '.join(unknown)}", file=sys.stderr)
            return 2
        mutants = [m for m in mutants if m.name in wanted]
    if args.scope == "core":
        outside = [m.name for m in mutants if not m.file.startswith("common/core/")]
        if args.only and outside:
            print(f"outside the core scope: {', '.join(outside)}", file=sys.stderr)
            return 2
        mutants = [m for m in mutants if m.file.startswith("common/core/")]
    if args.list:
        for m in mutants:
            print(f"{m.name:32} {m.file}:{m.line}")
        print(f"{len(mutants)} mutants, every edit matches exactly once")
        return 0

    own_scratch = args.scratch is None
    scratch = Scratch(args)
    scratch.log.write_text("")
    print(f"scratch tree {scratch.dir} (log {scratch.log}), scope {args.scope}, "
          f"{len(mutants)} mutants", flush=True)
    results = []
    try:
        scratch.prepare()
        t0 = time.monotonic()
        if not scratch.build_targets():
            print(f"the unmutated tree does not build (see {scratch.log})", file=sys.stderr)
            return 2
        failed = scratch.test()
        if failed:
            print(f"the unmutated tree fails its tests ({failed}; see {scratch.log})",
                  file=sys.stderr)
            return 2
        print(f"unmutated tree built and tested in {time.monotonic() - t0:.0f} s", flush=True)
        for i, m in enumerate(mutants, 1):
            path = scratch.src / m.file
            original = path.read_text()
            t = time.monotonic()
            try:
                path.write_text(m.apply(original))
                with open(scratch.log, "a") as f:
                    f.write(f"\n===== mutant {m.name}: {m.file}:{m.line}\n")
                if not scratch.build_targets():
                    outcome, by = "build-failed", ""
                else:
                    by = scratch.test()
                    outcome = "killed" if by else "survived"
            finally:
                path.write_text(original)
            results.append({"name": m.name, "file": m.file, "line": m.line, "outcome": outcome,
                            "by": by or "", "seconds": round(time.monotonic() - t, 1)})
            print(f"[{i}/{len(mutants)}] {outcome.upper():12} {m.name:32} {m.file}:{m.line}"
                  f"{'  by ' + by if by else ''}  ({time.monotonic() - t:.0f} s)", flush=True)
        scratch.build_targets()  # leave the scratch build matching the unmutated tree
    finally:
        if own_scratch and results:
            kept = Path(tempfile.gettempdir()) / f"coteach-mutation-{os.getpid()}.log"
            shutil.copyfile(scratch.log, kept)
            shutil.rmtree(scratch.dir, ignore_errors=True)
            print(f"log kept at {kept}")

    valid = [r for r in results if r["outcome"] != "build-failed"]
    killed = [r for r in valid if r["outcome"] == "killed"]
    survived = [r for r in valid if r["outcome"] == "survived"]
    broken = [r for r in results if r["outcome"] == "build-failed"]
    score = 100.0 * len(killed) / len(valid) if valid else 0.0
    print(f"mutation score: {len(killed)} killed of {len(valid)} mutants ({score:.1f} %), "
          f"{len(survived)} survived"
          + (f": {', '.join(r['name'] for r in survived)}" if survived else "")
          + (f"; {len(broken)} did not build: {', '.join(r['name'] for r in broken)}"
             if broken else ""))
    if args.json:
        Path(args.json).write_text(json.dumps({"scope": args.scope, "score": score,
                                               "results": results}, indent=1) + "\n")
    return 0 if valid and score >= args.min_score else 1


if __name__ == "__main__":
    sys.exit(main())
