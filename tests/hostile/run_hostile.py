#!/usr/bin/env python3
"""Hostile-input corpus: every kind of bad input, generated here (no big files are committed), fed
to the real binaries under a wall-clock bound (timeout) and a memory bound (prlimit --as).

Each case states its expected exit code and the message fragments stderr must contain. Every case
also asserts what the project promises for any input (docs/cli.md, "Bad input"):
  - no signal (no crash) and no hang (the wall-clock bound);
  - the inputs are unchanged (SHA-256 of every file in the case's directories, before and after);
  - nothing is left behind: an expected output of a failed run does not exist, and no temporary
    file (.NAME.tmp.PID.N) remains.

Usage:
  run_hostile.py cli COTEACH SOURCE_DIR
  run_hostile.py services BIN_DIR SOURCE_DIR   (BIN_DIR: the build tree's services/)
"""
import concurrent.futures
import hashlib
import os
import random
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time

MEMORY_LIMIT = 2 * 1024**3   # [bytes] prlimit --as for every run
TIMEOUT = 20.0               # [s] wall-clock bound for every run
MAX_STDERR = 4096            # [bytes] a message is one readable line, not megabytes


class Case:
    def __init__(self, name, argv, code=2, fragments=(), outputs=(), check=None, timeout=TIMEOUT,
                 stdin=None, fifo_writer=None, sigterm_after=None):
        self.name = name
        self.argv = [str(a) for a in argv]
        self.code = code
        self.fragments = list(fragments)
        self.outputs = [str(o) for o in outputs]   # must not exist after a failed run
        self.check = check                         # extra check: function(stdout, stderr) -> str
        self.timeout = timeout
        self.sigterm_after = sigterm_after         # [s] send SIGTERM if still running


_hash_cache = {}


def checksums(dirs):
    """SHA-256 and inode of every regular file (file type of anything else), by path. A file whose
    size, modification time and inode are unchanged is not hashed again."""
    out = {}
    for d in dirs:
        for root, _, files in os.walk(d):
            for f in files:
                p = os.path.join(root, f)
                st = os.lstat(p)
                if stat.S_ISREG(st.st_mode):
                    key = (p, st.st_size, st.st_mtime_ns, st.st_ino)
                    if key not in _hash_cache:
                        h = hashlib.sha256()
                        with open(p, 'rb') as fh:
                            for block in iter(lambda: fh.read(1 << 20), b''):
                                h.update(block)
                        _hash_cache[key] = h.hexdigest()
                    out[p] = (_hash_cache[key], st.st_ino)
                else:
                    out[p] = (stat.S_IFMT(st.st_mode), st.st_ino)
    return out


def temp_leftovers(dirs):
    found = []
    for d in dirs:
        for root, _, files in os.walk(d):
            found += [os.path.join(root, f) for f in files if '.tmp.' in f and f.startswith('.')]
    return found


def run_case(case, watched):
    argv = ['prlimit', f'--as={MEMORY_LIMIT}', '--'] + case.argv
    before = checksums(watched)
    start = time.monotonic()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        if case.sigterm_after is not None:
            try:
                out, err = proc.communicate(timeout=case.sigterm_after)
            except subprocess.TimeoutExpired:
                proc.send_signal(signal.SIGTERM)
                out, err = proc.communicate(timeout=case.timeout)
        else:
            out, err = proc.communicate(timeout=case.timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return f'hang: still running after {case.timeout} s'
    elapsed = time.monotonic() - start
    err_text = err.decode('utf-8', 'replace')
    problems = []
    if proc.returncode < 0:
        problems.append(f'killed by signal {-proc.returncode}')
    elif proc.returncode != case.code:
        problems.append(f'exit {proc.returncode}, expected {case.code}')
    for frag in case.fragments:
        if frag not in err_text:
            problems.append(f'stderr lacks {frag!r}')
    if len(err) > MAX_STDERR:
        problems.append(f'stderr is {len(err)} bytes (more than {MAX_STDERR})')
    after = checksums(watched)
    changed = [p for p in before if p not in case.outputs and after.get(p) != before[p]]
    if changed:
        problems.append('inputs changed: ' + ', '.join(changed[:3]))
    if case.code != 0:
        left = [o for o in case.outputs if os.path.lexists(o) and o not in before]
        if left:
            problems.append('output left behind: ' + ', '.join(left))
    tmp = temp_leftovers(watched)
    if tmp:
        problems.append('temporary files left: ' + ', '.join(tmp[:3]))
    if case.check and not problems:
        msg = case.check(out.decode('utf-8', 'replace'), err_text)
        if msg:
            problems.append(msg)
    if problems:
        return '; '.join(problems) + f' | stderr: {err_text[:300]!r}'
    return None, elapsed, err_text


def run_all(cases, watched, jobs=2):
    failures = 0
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        results = list(pool.map(lambda c: (c, run_case(c, watched)), cases))
    for case, r in results:
        if isinstance(r, tuple):
            _, elapsed, err = r
            first = err.strip().splitlines()[-1] if err.strip() else ''
            print(f'ok   {case.name} ({elapsed:.2f} s): {first[:160]}')
        else:
            failures += 1
            print(f'FAIL {case.name}: {r}')
    print(f'{len(cases) - failures} of {len(cases)} hostile cases meet the promise')
    return failures


# ---------------------------------------------------------------------------------------------
# Generators of hostile files

def write(path, data):
    mode = 'wb' if isinstance(data, bytes) else 'w'
    with open(path, mode) as f:
        f.write(data)
    return path


def yaml_bomb(levels=9):
    """The billion-laughs pattern: each alias list doubles nine times over."""
    lines = ['a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]']
    for i in range(1, levels):
        prev = f'*a{i - 1}'
        lines.append(f'a{i}: &a{i} [{", ".join([prev] * 9)}]')
    return '\n'.join(lines) + '\n'


def deep_seq(depth=10000):
    return '[' * depth + ']' * depth + '\n'


def deep_map(depth=200):
    return ''.join('  ' * i + f'k{i}:\n' for i in range(depth)) + '  ' * depth + 'v\n'


def many_numbers(count=3_000_000):
    return 'values: [' + ', '.join(['1'] * count) + ']\n'


def mkfifo(path):
    os.mkfifo(path)
    return path


def char_device(path):
    """A character device of our own (a copy of /dev/null's numbers), or None when not allowed."""
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        return path
    except (PermissionError, OSError):
        return None


# ---------------------------------------------------------------------------------------------
# The offline command

def cli_cases(coteach, src, work):
    C = coteach
    run = lambda *a: subprocess.run([C, '--log-level', 'warn', *map(str, a)], check=True,
                                    stdout=subprocess.DEVNULL)
    good = os.path.join(work, 'good')
    run('simulate', '--demos', 2, '--seed', 9, '--cycles', 1, '--out', good)
    os.makedirs(os.path.join(work, 'p'))
    policy = os.path.join(work, 'p', 'policy.yaml')
    run('train', os.path.join(good, 'manifest.yaml'), '--out', policy)
    manifest = os.path.join(good, 'manifest.yaml')
    csv0 = os.path.join(good, 'demo_000.csv')
    robot = os.path.join(good, 'robot.yaml')
    h = os.path.join(work, 'h')   # hostile files
    os.makedirs(h)
    out = lambda name: os.path.join(work, 'out', name)
    os.makedirs(os.path.join(work, 'out'))
    cases = []

    def dataset(name, csv_text=None, robot_text=None, manifest_text=None, labels_text=None):
        """A copy of the good dataset with one file replaced."""
        d = os.path.join(h, name)
        shutil.copytree(good, d)
        if csv_text is not None:
            write(os.path.join(d, 'demo_000.csv'), csv_text)
        if robot_text is not None:
            write(os.path.join(d, 'robot.yaml'), robot_text)
        if manifest_text is not None:
            write(os.path.join(d, 'manifest.yaml'), manifest_text)
        if labels_text is not None:
            write(os.path.join(d, 'demo_000.labels.csv'), labels_text)
        return os.path.join(d, 'manifest.yaml')

    with open(csv0) as f:
        csv_lines = f.read().splitlines(keepends=True)
    with open(robot) as f:
        robot_text = f.read()
    with open(manifest) as f:
        manifest_text = f.read()
    with open(policy, 'rb') as f:
        policy_bytes = f.read()

    # -- data loss: an output that is one of the run's inputs ----------------------------------
    cases.append(Case('train --out MANIFEST', [C, 'train', manifest, '--out', manifest],
                      fragments=["'--out'", 'input file']))
    cases.append(Case('segment --out a recording', [C, 'segment', manifest, '--out', csv0],
                      fragments=["'--out'", 'input file']))
    cases.append(Case('instruct P M --out P', [C, 'instruct', policy, manifest, '--out', policy],
                      fragments=["'--out'", 'input file']))
    link = os.path.join(h, 'hardlink.csv')
    os.link(os.path.join(good, 'demo_001.csv'), link)
    cases.append(Case('train --out a hard link to a recording', [C, 'train', manifest, '--out', link],
                      fragments=["'--out'", 'input file']))
    sym = os.path.join(h, 'symlink.yaml')
    os.symlink(robot, sym)
    cases.append(Case('segment --out a symlink to the robot', [C, 'segment', manifest, '--out', sym],
                      fragments=["'--out'", 'input file']))
    cfg = write(os.path.join(h, 'params.yaml'), 'segmentation:\n  eta: 0.5\n')
    cases.append(Case('calibrate --config C --out C',
                      [C, 'calibrate', manifest, '--config', cfg, '--out', cfg,
                       '--eta-grid', '0.5', '--duration-grid', '0.1'],
                      fragments=["'--out'", 'input file']))
    cases.append(Case('rehearse --trace the policy',
                      [C, 'rehearse', policy, '--trace', policy, '--placements', 1],
                      fragments=["'--trace'", 'input file']))
    cases.append(Case('train --out a directory', [C, 'train', manifest, '--out', h],
                      fragments=["'--out'", 'directory']))
    dev = char_device(os.path.join(work, 'out', 'nulldev'))
    if dev:
        def still_device(_o, _e, dev=dev):
            return None if stat.S_ISCHR(os.lstat(dev).st_mode) else f'{dev} is no longer a device'
        cases.append(Case('train --out a character device', [C, 'train', manifest, '--out', dev],
                          code=0, check=still_device))
        cases.append(Case('instruct --out a character device',
                          [C, 'instruct', policy, manifest, '--out', dev], code=0,
                          check=still_device))
    else:
        print('note: cannot create a character device here; device-output cases skipped')

    # -- files that are not regular files, for every format ------------------------------------
    fifo = mkfifo(os.path.join(h, 'fifo'))
    specials = [('/dev/zero', 'character device'), (fifo, 'FIFO'), (h, 'directory')]
    for path, what in specials:
        tag = os.path.basename(path)
        cases.append(Case(f'policy is {tag}', [C, 'inspect', path], fragments=[what]))
        cases.append(Case(f'training config is {tag}',
                          [C, 'train', manifest, '--config', path, '--out', out(f'c-{tag}.yaml')],
                          fragments=['--config', what], outputs=[out(f'c-{tag}.yaml')]))
        cases.append(Case(f'manifest is {tag}', [C, 'train', path, '--out', out(f'm-{tag}.yaml')],
                          fragments=[what], outputs=[out(f'm-{tag}.yaml')]))
        cases.append(Case(f'robot is {tag}',
                          [C, 'simulate', '--robot', path, '--out', out(f'r-{tag}')],
                          fragments=['--robot', what], outputs=[out(f'r-{tag}')]))
        cases.append(Case(f'study config is {tag}',
                          [C, 'study', '--config', path, '--out', out(f's-{tag}')],
                          fragments=['--config', what], outputs=[out(f's-{tag}')]))
        m = dataset(f'csv-{tag}', manifest_text=manifest_text.replace('demo_000.csv', path, 1))
        cases.append(Case(f'recording is {tag}', [C, 'train', m, '--out', out(f'd-{tag}.yaml')],
                          fragments=['demos[0].file', what], outputs=[out(f'd-{tag}.yaml')]))
        m = dataset(f'robot-{tag}', manifest_text=manifest_text.replace('robot.yaml', path, 1))
        cases.append(Case(f'manifest robot is {tag}',
                          [C, 'train', m, '--out', out(f'mr-{tag}.yaml')],
                          fragments=["field 'robot'", what], outputs=[out(f'mr-{tag}.yaml')]))
        m = dataset(f'labels-{tag}')
        lab = os.path.join(os.path.dirname(m), 'demo_000.labels.csv')
        os.remove(lab)
        if os.path.isdir(path):
            os.mkdir(lab)
        else:
            os.symlink(path, lab)
        cases.append(Case(f'labels are {tag}',
                          [C, 'calibrate', m, '--eta-grid', '0.5', '--duration-grid', '0.1'],
                          fragments=['demo_000.labels.csv', what]))

    # -- size limits, for every format ---------------------------------------------------------
    big_config = write(os.path.join(h, 'numbers.yaml'), many_numbers())   # 6 MB, 3 M numbers
    cases.append(Case('6 MB config of 3 million numbers',
                      [C, 'train', manifest, '--config', big_config, '--out', out('big.yaml')],
                      fragments=['numbers.yaml', 'limit', 'config'], outputs=[out('big.yaml')],
                      timeout=5))
    big_policy = write(os.path.join(h, 'big_policy.yaml'),
                       policy_bytes + b'#' + b'x' * (5 * 1024 * 1024) + b'\n')
    cases.append(Case('5 MB policy', [C, 'inspect', big_policy],
                      fragments=['big_policy.yaml', 'limit', 'policy'], timeout=5))
    m = dataset('oneline', csv_text='time,' + '1,' * (25 * 1024 * 1024) + '\n')
    cases.append(Case('50 MB one-line CSV', [C, 'train', m, '--out', out('oneline.yaml')],
                      fragments=['demo_000.csv:1', 'line longer than', 'byte offset'],
                      outputs=[out('oneline.yaml')], timeout=5))
    m = dataset('longname', csv_text='time,' + 'x' * (50 * 1024 * 1024) + '\n0,1\n')
    cases.append(Case('50 MB column name', [C, 'train', m, '--out', out('longname.yaml')],
                      fragments=['demo_000.csv:1', 'line longer than'],
                      outputs=[out('longname.yaml')], timeout=5))
    m = dataset('widename', csv_text=csv_lines[0].rstrip('\n') + ',' + 'y' * 60000 + '\n' +
                ''.join(csv_lines[1:]))
    cases.append(Case('60 KB column name (under the line limit)',
                      [C, 'train', m, '--out', out('widename.yaml')],
                      fragments=['demo_000.csv', 'bytes)'], outputs=[out('widename.yaml')]))
    m = dataset('bigfield', csv_text=csv_lines[0] + csv_lines[1].replace(',', ',' + '9' * 50000 + 'x', 1) +
                ''.join(csv_lines[2:]))
    cases.append(Case('50 KB field', [C, 'train', m, '--out', out('bigfield.yaml')],
                      fragments=['demo_000.csv:2', 'byte offset', 'not a number'],
                      outputs=[out('bigfield.yaml')]))
    m = dataset('bigrobot', robot_text=robot_text + '#' * (2 * 1024 * 1024) + '\n')
    cases.append(Case('2 MB robot description', [C, 'train', m, '--out', out('bigrobot.yaml')],
                      fragments=['robot.yaml', 'limit', 'robot'], outputs=[out('bigrobot.yaml')]))
    m = dataset('bigmanifest', manifest_text=manifest_text + '#' * (17 * 1024 * 1024) + '\n')
    cases.append(Case('17 MB manifest', [C, 'train', m, '--out', out('bigmanifest.yaml')],
                      fragments=['manifest.yaml', 'limit', 'manifest'],
                      outputs=[out('bigmanifest.yaml')]))
    cases.append(Case('policy over a lowered limit (--input-limit)',
                      [C, '--input-limit', 'policy=10K', 'inspect', policy],
                      fragments=['policy.yaml', 'limit of 10 KiB', 'policy']))
    cases.append(Case('malformed --input-limit', [C, '--input-limit', 'policy=lots', 'inspect', policy],
                      fragments=['--input-limit']))
    cases.append(Case('malformed COTEACH_INPUT_LIMITS',
                      ['env', 'COTEACH_INPUT_LIMITS=nosuch=1M', C, 'inspect', policy],
                      fragments=['COTEACH_INPUT_LIMITS', 'nosuch']))

    # -- YAML bombs and deep nesting, in every YAML format ------------------------------------
    for kind, text in [('alias bomb', yaml_bomb()), ('10000-deep sequence', deep_seq()),
                       ('200-deep mapping', deep_map())]:
        f = write(os.path.join(h, kind.replace(' ', '_') + '.yaml'), text)
        frag = 'YAML anchors (&name) are not supported' if 'alias' in kind else 'nested more than'
        cases.append(Case(f'{kind} as training config',
                          [C, 'train', manifest, '--config', f, '--out', out('bomb.yaml')],
                          fragments=[frag], outputs=[out('bomb.yaml')], timeout=5))
        cases.append(Case(f'{kind} as policy', [C, 'inspect', f], fragments=[frag], timeout=5))
        cases.append(Case(f'{kind} as robot', [C, 'simulate', '--robot', f, '--out', out('bombsim')],
                          fragments=[frag], outputs=[out('bombsim')], timeout=5))
        cases.append(Case(f'{kind} as study config',
                          [C, 'study', '--config', f, '--out', out('bombstudy')],
                          fragments=[frag], outputs=[out('bombstudy')], timeout=5))
        m = dataset('bomb-' + kind.replace(' ', '_'), manifest_text=text)
        cases.append(Case(f'{kind} as manifest', [C, 'train', m, '--out', out('bombm.yaml')],
                          fragments=[frag], outputs=[out('bombm.yaml')], timeout=5))
        m = dataset('bombr-' + kind.replace(' ', '_'), robot_text=text)
        cases.append(Case(f'{kind} as manifest robot', [C, 'train', m, '--out', out('bombr.yaml')],
                          fragments=[frag], outputs=[out('bombr.yaml')], timeout=5))

    # -- byte flips and truncations of a policy ------------------------------------------------
    rng = random.Random(11)
    for i in range(24):
        pos = rng.randrange(len(policy_bytes))
        flipped = bytearray(policy_bytes)
        flipped[pos] ^= 1 << rng.randrange(8)
        f = write(os.path.join(h, f'flip{i:02d}.yaml'), bytes(flipped))
        cases.append(Case(f'policy with bit flipped at byte {pos}', [C, 'inspect', f],
                          fragments=[f'flip{i:02d}.yaml']))
    for frac in [0.0, 0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99]:
        n = int(len(policy_bytes) * frac)
        f = write(os.path.join(h, f'trunc{n}.yaml'), policy_bytes[:n])
        cases.append(Case(f'policy truncated to {n} bytes', [C, 'inspect', f],
                          fragments=[f'trunc{n}.yaml']))
    f = write(os.path.join(h, 'trunc-last.yaml'), policy_bytes[:-1])
    # Only the final newline is gone: the content and its hash are intact, the policy is valid.
    cases.append(Case('policy without its final newline', [C, 'inspect', f], code=0))
    f = write(os.path.join(h, 'garbage.yaml'), bytes(rng.randrange(256) for _ in range(4096)))
    cases.append(Case('policy of random bytes', [C, 'inspect', f], fragments=['garbage.yaml']))
    f = write(os.path.join(h, 'nul.yaml'), policy_bytes.replace(b'\n', b'\n\0', 1))
    cases.append(Case('policy with a NUL byte', [C, 'inspect', f], fragments=['nul.yaml']))
    f = write(os.path.join(h, 'empty.yaml'), b'')
    cases.append(Case('empty policy', [C, 'inspect', f], fragments=['empty.yaml']))

    # -- values that would make the model non-finite -------------------------------------------
    m = dataset('maxvel', robot_text=robot_text.replace('max_velocity: ', 'max_velocity: 1e308 #', 1))
    cases.append(Case('max_velocity 1e308', [C, 'train', m, '--out', out('maxvel.yaml')],
                      fragments=['robot.yaml:', 'max_velocity', 'at most'],
                      outputs=[out('maxvel.yaml')]))
    header = csv_lines[0].rstrip('\n').split(',')
    vel = header.index('swing.vel')
    row = csv_lines[5].rstrip('\n').split(',')
    row[vel] = '1e308'
    m = dataset('bigvel', csv_text=''.join(csv_lines[:5]) + ','.join(row) + '\n' +
                ''.join(csv_lines[6:]))
    cases.append(Case('a velocity of 1e308 in one row', [C, 'train', m, '--out', out('bigvel.yaml')],
                      fragments=['demo_000.csv:6', "field 'swing.vel'", 'too large'],
                      outputs=[out('bigvel.yaml')]))
    tiny = 'time,' + ','.join(c for c in header if c.endswith('.pos')) + '\n' + ''.join(
        f'{i * 1e-300!r},' + ','.join(['0.1'] * sum(c.endswith('.pos') for c in header)) + '\n'
        for i in range(10))
    m = dataset('tinystep', csv_text=tiny)
    cases.append(Case('time steps of 1e-300 s', [C, 'train', m, '--out', out('tiny.yaml')],
                      fragments=['demo_000.csv:3', "field 'time'", 'time step'],
                      outputs=[out('tiny.yaml')]))
    pos_only = ['time'] + [c for c in header if c.endswith('.pos')]
    idx = [header.index(c) for c in pos_only]
    rows = [l.rstrip('\n').split(',') for l in csv_lines[1:]]
    lines = [','.join(pos_only)] + [','.join(r[i] for i in idx) for r in rows]
    lines[4] = ','.join([lines[4].split(',')[0], '999999'] + lines[4].split(',')[2:])
    m = dataset('posjump', csv_text='\n'.join(lines) + '\n')
    # 999999 rad in one sample 0.04 s after its neighbours: a computed velocity of ~1.2e7 rad/s.
    cases.append(Case('position jump giving a huge computed velocity',
                      [C, 'train', m, '--out', out('jump.yaml')],
                      fragments=['demo_000.csv:', 'swing.pos', 'velocity computed'],
                      outputs=[out('jump.yaml')]))
    m = dataset('objfar', manifest_text=re.sub(r'\[[^,\]]+,', '[1e300,', manifest_text, count=1))
    cases.append(Case('object position 1e300', [C, 'train', m, '--out', out('objfar.yaml')],
                      fragments=['manifest.yaml:'], outputs=[out('objfar.yaml')]))
    m = dataset('rate', robot_text=robot_text.replace('sample_rate: ', 'sample_rate: 1e6 #', 1))
    cases.append(Case('robot sample_rate 1e6', [C, 'train', m, '--out', out('rate.yaml')],
                      fragments=['robot.yaml:', 'sample_rate'], outputs=[out('rate.yaml')]))
    fast = write(os.path.join(h, 'fast_robot.yaml'),
                 robot_text.replace('sample_rate: ', 'sample_rate: 1e6 #', 1))
    cases.append(Case('simulate with a robot at 1 MHz',
                      [C, 'simulate', '--robot', fast, '--out', out('fast')],
                      fragments=['fast_robot.yaml:', 'sample_rate'], outputs=[out('fast')]))

    # -- CSV details ---------------------------------------------------------------------------
    m = dataset('bom', csv_text='\ufeff' + ''.join(csv_lines))
    cases.append(Case('CSV with a UTF-8 byte order mark', [C, 'train', m, '--out', out('bom.yaml')],
                      code=0))
    m = dataset('bomyaml', robot_text='\ufeff' + robot_text, manifest_text='\ufeff' + manifest_text)
    cases.append(Case('YAML files with a byte order mark',
                      [C, 'train', m, '--out', out('bomyaml.yaml')], code=0))
    m = dataset('nulcsv', csv_text=''.join(csv_lines[:3]) + '\0' + ''.join(csv_lines[3:]))
    cases.append(Case('CSV with a NUL byte', [C, 'train', m, '--out', out('nulcsv.yaml')],
                      fragments=['demo_000.csv:4'], outputs=[out('nulcsv.yaml')]))
    m = dataset('crlf', csv_text=''.join(l.replace('\n', '\r\n') for l in csv_lines))
    cases.append(Case('CSV with CRLF line ends', [C, 'train', m, '--out', out('crlf.yaml')], code=0))
    m = dataset('emptycsv', csv_text='')
    cases.append(Case('empty CSV', [C, 'train', m, '--out', out('emptycsv.yaml')],
                      fragments=['demo_000.csv', 'no header'], outputs=[out('emptycsv.yaml')]))
    m = dataset('badlabels', labels_text='time,primitive\n' + 'x' * 70000 + '\n')
    cases.append(Case('label file with a 70 KB line',
                      [C, 'calibrate', m, '--eta-grid', '0.5', '--duration-grid', '0.1'],
                      fragments=['demo_000.labels.csv:2', 'line longer than']))

    # -- the command line ----------------------------------------------------------------------
    for name, args, frag in [
        ('unknown option', ['train', manifest, '--out', out('x.yaml'), '--colour', 'red'], '--colour'),
        ('missing --out', ['train', manifest], '--out'),
        ('no subcommand', [], 'subcommand'),
        ('unknown subcommand', ['teach'], 'subcommand'),
        ('--demos abc', ['simulate', '--demos', 'abc', '--out', out('abc')], '--demos'),
        ('--demos -1', ['simulate', '--demos', '-1', '--out', out('neg')], '--demos'),
        ('--demos 0', ['simulate', '--demos', '0', '--out', out('zero')], '--demos'),
        ('--cycles 1000000000', ['simulate', '--cycles', '1000000000', '--out', out('cyc')], '--cycles'),
        ('--seed -1', ['simulate', '--seed', '-1', '--out', out('seed')], '--seed'),
        ('--position-noise nan', ['simulate', '--position-noise', 'nan', '--out', out('pn')],
         '--position-noise'),
        ('--eta ""', ['train', manifest, '--eta', '', '--out', out('eta.yaml')], '--eta'),
        ('--eta nan', ['train', manifest, '--eta', 'nan', '--out', out('eta.yaml')], '--eta'),
        ('--eta 1.5', ['train', manifest, '--eta', '1.5', '--out', out('eta.yaml')], '--eta'),
        ('--lambda inf', ['train', manifest, '--lambda', 'inf', '--out', out('lam.yaml')], '--lambda'),
        ('--min-duration -1', ['train', manifest, '--min-duration', '-1', '--out', out('md.yaml')],
         '--min-duration'),
        ('--eta-grid nan', ['calibrate', manifest, '--eta-grid', 'nan', '--out', out('cal.yaml')],
         '--eta-grid'),
        ('--duration-grid -5', ['calibrate', manifest, '--duration-grid', '-5', '--out',
                                out('cal.yaml')], '--duration-grid'),
        ('--tolerance -1', ['calibrate', manifest, '--tolerance', '-1'], '--tolerance'),
        ('--eta-grid of 101 values', ['calibrate', manifest, '--eta-grid',
                                      ','.join(['0.5'] * 101)], '--eta-grid'),
        ('--pattern ""', ['instruct', policy, manifest, '--pattern', ''], '--pattern'),
        ('--pattern nosuch', ['instruct', policy, manifest, '--pattern', 'nosuch', '--out',
                              out('pat.jsonl')], '--pattern'),
        ('--world nosuch', ['simulate', '--world', 'nosuch', '--out', out('world')], '--world'),
        ('--placements 0', ['rehearse', policy, '--placements', '0'], '--placements'),
        ('--placements 1e9', ['rehearse', policy, '--placements', '1000000000'], '--placements'),
        ('--reaction nan', ['rehearse', policy, '--reaction', 'nan'], '--reaction'),
        ('--participants 100000000', ['study', '--participants', '100000000', '--out',
                                      out('st')], '--participants'),
        ('--log-level loud', ['--log-level', 'loud', 'inspect', policy], '--log-level'),
        ('missing manifest', ['train', os.path.join(h, 'nosuch.yaml'), '--out', out('ns.yaml')],
         'nosuch.yaml'),
    ]:
        outs = [a for a in args if a.startswith(os.path.join(work, 'out'))]
        cases.append(Case(f'command line: {name}', [C, *args], fragments=[frag], outputs=outs))
    cases.append(Case('--help', [C, '--help'], code=0))
    cases.append(Case('train --help', [C, 'train', '--help'], code=0))
    cases.append(Case('--version', [C, '--version'], code=0))
    return cases, [good, h, os.path.dirname(policy)]


# ---------------------------------------------------------------------------------------------
# The services' --config

SERVICES = {
    # binary: (directory under services/, a minimal valid config's keys)
    'coteach-policy-server': ('policy_server', 'robot: {robot}\n'),
    'coteach-trainer': ('trainer', 'model_store: {store}\n'),
    'coteach-segmenter': ('segmenter', ''),
    'coteach-ingest': ('ingest', 'dataset_dir: {data}\nrobot: {robot}\n'),
    'coteach-display': ('display', 'robot: {robot}\nhttp_enabled: false\n'),
    'coteach-sim': ('sim_node', 'robot: {robot}\n'),
}


def service_cases(bindir, src, work):
    robot = os.path.join(src, 'config', 'robots', 'excavator.yaml')
    h = os.path.join(work, 'h')
    os.makedirs(h)
    store = os.path.join(work, 'store')
    data = os.path.join(work, 'data')
    regular = write(os.path.join(h, 'regular_file'), 'not a directory\n')
    fifo = mkfifo(os.path.join(h, 'fifo'))
    cases = []
    for binary, (sub, minimal) in SERVICES.items():
        exe = os.path.join(bindir, sub, binary)
        base = minimal.format(robot=robot, store=store, data=data)

        def cfg(name, text, binary=binary):
            return write(os.path.join(h, f'{binary}-{name}.yaml'), text)

        cases.append(Case(f'{binary} --config /dev/zero', [exe, '--config', '/dev/zero'],
                          fragments=['/dev/zero', 'character device'], timeout=5))
        # A FIFO nobody writes: refused at once; SIGTERM after 3 s would end a blocked start.
        cases.append(Case(f'{binary} --config FIFO', [exe, '--config', fifo],
                          fragments=['fifo', 'FIFO'], timeout=5, sigterm_after=3))
        cases.append(Case(f'{binary} --config DIR', [exe, '--config', h], fragments=['--config'],
                          timeout=5))
        cases.append(Case(f'{binary} --config missing', [exe, '--config', os.path.join(h, 'nope')],
                          fragments=['--config'], timeout=5))
        cases.append(Case(f'{binary} alias bomb', [exe, '--config', cfg('bomb', yaml_bomb())],
                          fragments=['YAML anchors (&name) are not supported'], timeout=5))
        cases.append(Case(f'{binary} deep nesting', [exe, '--config', cfg('deep', deep_seq())],
                          fragments=['nested'], timeout=5))
        cases.append(Case(f'{binary} 6 MB of numbers',
                          [exe, '--config', cfg('numbers', many_numbers())],
                          fragments=['limit', 'config'], timeout=5))
        cases.append(Case(f'{binary} unknown key',
                          [exe, '--config', cfg('unknown', base + 'colour: red\n')],
                          fragments=[f'{binary}-unknown.yaml:{base.count(chr(10)) + 1}', 'colour'],
                          timeout=5))
        cases.append(Case(f'{binary} status_period_ms not a number',
                          [exe, '--config', cfg('period', base + 'status_period_ms: lots\n')],
                          fragments=['status_period_ms'], timeout=5))
        cases.append(Case(f'{binary} --domain 999', [exe, '--domain', '999'],
                          fragments=['--domain'], timeout=5))
        cases.append(Case(f'{binary} unknown option', [exe, '--colour', 'red'],
                          fragments=['--colour'], timeout=5))
        cases.append(Case(f'{binary} --help', [exe, '--help'], code=0, timeout=5))
        cases.append(Case(f'{binary} binary garbage',
                          [exe, '--config', cfg('garbage', bytes(range(256)) * 4)], timeout=5))
    ps = os.path.join(bindir, 'policy_server', 'coteach-policy-server')
    tr = os.path.join(bindir, 'trainer', 'coteach-trainer')
    sg = os.path.join(bindir, 'segmenter', 'coteach-segmenter')
    ig = os.path.join(bindir, 'ingest', 'coteach-ingest')
    dp = os.path.join(bindir, 'display', 'coteach-display')
    sm = os.path.join(bindir, 'sim_node', 'coteach-sim')
    W = lambda n, t: write(os.path.join(h, n + '.yaml'), t)
    cross = [
        ('policy server: unknown pattern', ps, f'robot: {robot}\npattern: nosuch\n', ':2', 'pattern'),
        ('policy server: missing robot', ps, f'robot: {h}/nosuch.yaml\n', ':1', 'robot'),
        ('policy server: robot is a FIFO', ps, f'robot: {fifo}\n', ':1', 'FIFO'),
        ('policy server: model_store is a file', ps, f'robot: {robot}\nmodel_store: {regular}\n',
         ':2', 'model_store'),
        ('policy server: keep_versions 1e9', ps, f'robot: {robot}\nkeep_versions: 1000000000\n',
         ':2', 'keep_versions'),
        ('trainer: params points nowhere', tr, f'model_store: {store}\nparams: {h}/nosuch.yaml\n',
         ':2', 'params'),
        ('trainer: model_store is a file', tr, f'model_store: {regular}\n', ':1', 'model_store'),
        ('segmenter: params points nowhere', sg, f'params: {h}/nosuch.yaml\n', ':1', 'params'),
        ('segmenter: params is /dev/zero', sg, 'params: /dev/zero\n', ':1', 'params'),
        ('ingest: dataset_dir is a file', ig, f'dataset_dir: {regular}\nrobot: {robot}\n', ':1',
         'dataset_dir'),
        ('ingest: missing robot', ig, f'dataset_dir: {data}\nrobot: {h}/nosuch.yaml\n', ':2',
         'robot'),
        ('display: unknown pattern', dp, f'robot: {robot}\npattern: nosuch\nhttp_enabled: false\n',
         ':2', 'pattern'),
        ('display: missing robot', dp, f'robot: {h}/nosuch.yaml\n', ':1', 'robot'),
        ('display: match_band nan', dp, f'robot: {robot}\nmatch_band: .nan\nhttp_enabled: false\n',
         ':2', "field 'match_band'"),
        ('sim: unknown pattern', sm, f'robot: {robot}\npattern: nosuch\n', ':2', 'pattern'),
        ('sim: demos 1e9', sm, 'demos: 1000000000\n', ':1', 'demos'),
        ('sim: speed nan', sm, 'speed: .nan\n', ':1', 'speed'),
        ('sim: missing study file', sm, f'study: {h}/nosuch.yaml\n', ':1', 'study'),
        ('sim: manifest is a directory', sm, f'manifest: {h}\n', ':1', 'manifest'),
    ]
    for name, exe, text, line, frag in cross:
        f = W(re.sub(r'[^A-Za-z0-9_-]', '_', name), text)
        cases.append(Case(name, [exe, '--config', f],
                          fragments=[os.path.basename(f) + line, frag], timeout=5))
    return cases, [h]


def main():
    mode, target, src = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
    if not shutil.which('prlimit'):
        print('prlimit not found (util-linux)')
        return 1
    work = tempfile.mkdtemp(prefix='coteach-hostile-')
    os.environ.pop('COTEACH_INPUT_LIMITS', None)
    try:
        start = time.monotonic()
        if mode == 'cli':
            cases, watched = cli_cases(target, src, work)
        else:
            cases, watched = service_cases(target, src, work)
        failures = run_all(cases, watched)
        print(f'{time.monotonic() - start:.1f} s')
        return 1 if failures else 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == '__main__':
    sys.exit(main())
