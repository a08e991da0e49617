"""A real 2-node Ray cluster (`ray start`) in a private network namespace, and one command on it.

    unshare -n python tests/evolution/netns_cluster.py DIR COMMANDS.json

Run it only as the child of `unshare -n` (it refuses otherwise): the namespace has nothing
but loopback, so every Ray process binds 127.0.0.1 and no traffic leaves the machine. It
brings loopback up, writes a token to DIR/auth_token (token authentication on), starts a
head and a worker node with `ray start --num-cpus=1` (Ray's temporary files under DIR), then runs
each command of COMMANDS.json (a list of {"args": [...], "env": {...}, "kill_worker_after":
N}; env entries with a null value are removed) as
`shepherd ARGS --cluster auto`; with kill_worker_after N it SIGKILLs the worker node's
processes once N lines are in the run_00/log.jsonl of the command's --out. Last, every
process of the namespace but this one is killed (no `ray stop`: that would reach every Ray
on a shared machine), and one JSON line reports each command's exit status, stdout and
stderr, and the processes left.
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import secrets
import signal
import subprocess
import sys
import time

PORT = 6390
WORKER_PORTS = ['--dashboard-agent-listen-port=52366', '--metrics-export-port=0',
                '--runtime-env-agent-port=0', '--dashboard-agent-grpc-port=0']


def netns() -> str:
    return os.readlink('/proc/self/ns/net')


def namespace_pids() -> list[int]:
    """Processes of this network namespace except this one."""
    mine, out = netns(), []
    for p in Path('/proc').iterdir():
        if not p.name.isdigit() or int(p.name) == os.getpid():
            continue
        try:
            if os.readlink(p / 'ns' / 'net') == mine:
                out.append(int(p.name))
        except OSError:
            continue
    return out


def cmdline(pid: int) -> str:
    try:
        return Path(f'/proc/{pid}/cmdline').read_bytes().replace(b'\0', b' ').decode()
    except OSError:
        return ''


def kill_all() -> None:
    for _ in range(20):
        pids = namespace_pids()
        if not pids:
            return
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        time.sleep(0.1)


def node_pids(node_name: str) -> list[int]:
    """The raylet of node `node_name` and every process it started (its workers, agents)."""
    raylets = [p for p in namespace_pids()
               if '/raylet ' in cmdline(p) and f'--node-name={node_name} ' in cmdline(p) + ' ']
    out = list(raylets)
    for pid in namespace_pids():
        try:
            ppid = int(Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        if ppid in raylets:
            out.append(pid)
    return out


def ray_start(env, *args) -> None:
    ray = str(Path(sys.executable).with_name('ray'))
    done = subprocess.run([ray, 'start', '--num-cpus=1', '--node-ip-address=127.0.0.1',
                           '--disable-usage-stats', *args], env=env, capture_output=True,
                          text=True, timeout=180)
    if done.returncode != 0:
        raise SystemExit(f'ray start {" ".join(args)} failed:\n{done.stdout}\n{done.stderr}')


def run_command(env, spec) -> dict:
    args = list(spec['args'])
    cmd = [sys.executable, '-m', 'shepherd_evolution.cli', *args, '--cluster', 'auto']
    env = dict(env)
    for k, v in spec.get('env', {}).items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    report = {}
    if spec.get('kill_worker_after'):
        log = Path(args[args.index('--out') + 1]) / 'run_00' / 'log.jsonl'
        while proc.poll() is None:
            if log.exists() and log.read_text().count('\n') >= spec['kill_worker_after']:
                pids = node_pids('worker')
                for pid in pids:
                    os.kill(pid, signal.SIGKILL)
                report['killed'] = len(pids)
                break
            time.sleep(0.05)
    stdout, stderr = proc.communicate(timeout=900)
    report.update(returncode=proc.returncode, stdout=stdout, stderr=stderr,
                  seconds=round(time.monotonic() - t0, 1))
    return report


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('dir')
    ap.add_argument('commands', help='JSON file: [{"args": [...], "kill_worker_after": N}]')
    ap.add_argument('--head-args', default='', help='more options of the head\'s ray start')
    a = ap.parse_args()
    links = subprocess.run(['ip', '-o', 'link', 'show'], capture_output=True, text=True).stdout
    if [ln.split(':')[1].strip() for ln in links.splitlines()] != ['lo']:
        raise SystemExit('netns_cluster.py: not in a private network namespace (unshare -n)')
    subprocess.run(['ip', 'link', 'set', 'lo', 'up'], check=True)
    root = Path(a.dir)
    root.mkdir(parents=True, exist_ok=True)
    token = root / 'auth_token'
    token.write_text(secrets.token_hex(32))
    env = dict(os.environ, RAY_AUTH_MODE='token', RAY_AUTH_TOKEN_PATH=str(token),
               RAY_ADDRESS=f'127.0.0.1:{PORT}')
    env.pop('RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER', None)
    report = {'commands': []}
    t0 = time.monotonic()
    try:
        ray_start(env, '--head', f'--port={PORT}', '--include-dashboard=false',
                  f'--temp-dir={root / "ray"}', '--node-name=head', *a.head_args.split())
        ray_start(env, f'--address=127.0.0.1:{PORT}', '--node-name=worker', *WORKER_PORTS)
        report['start_seconds'] = round(time.monotonic() - t0, 1)
        for spec in json.loads(Path(a.commands).read_text()):
            report['commands'].append(run_command(env, spec))
    finally:
        kill_all()
        report['leftover'] = len(namespace_pids())
    print(json.dumps(report))
    return 0


if __name__ == '__main__':
    sys.exit(main())
