"""Enki's shared library and shepherd's C binding of it (enki_shim.cpp), built once and cached.

Enki comes from Debian's packages (`python3-enki2` brings libenki, `libenki-dev` its headers).
The binding is compiled on first use into ``$SHEPHERD_ENKI_CACHE`` (default
``~/.cache/shepherd/enki``), keyed by its source and Enki's library, so every process after the
first loads it; `scripts/setup` builds it. ``SHEPHERD_ENKI_PREFIX`` names another install prefix.
"""
from __future__ import annotations

import ctypes
import functools
import hashlib
import os
from pathlib import Path
import shutil
import subprocess
import tempfile

from ..errors import ConfigError

SHIM_SOURCE = Path(__file__).with_name('enki_shim.cpp')
INSTALL_HINT = ('apt-get install python3-enki2 libenki-dev (Debian or Ubuntu; '
                'scripts/setup does it when run as root)')
_P = ctypes.POINTER(ctypes.c_double)


def _prefixes() -> list[Path]:
    env = os.environ.get('SHEPHERD_ENKI_PREFIX')
    return [Path(env)] if env else [Path('/usr'), Path('/usr/local')]


def find_enki() -> tuple[Path, Path]:
    """Return (include dir, libenki.so) of an installed Enki; a one-line ConfigError if none."""
    for prefix in _prefixes():
        header = prefix / 'include' / 'enki' / 'PhysicalEngine.h'
        libs = [prefix / d / 'libenki.so' for d in ('lib', 'lib/x86_64-linux-gnu',
                                                    'lib/aarch64-linux-gnu', 'lib64')]
        lib = next((p for p in libs if p.exists()), None)
        if header.exists() and lib is not None:
            return prefix / 'include', lib
    where = ', '.join(str(p) for p in _prefixes())
    raise ConfigError(f'engine=enki needs Enki (libenki and its headers, not found under '
                      f'{where}); install it: {INSTALL_HINT}')


def _digest(*paths: Path) -> str:
    h = hashlib.sha256()
    for p in paths:
        h.update(p.resolve().read_bytes())
    return h.hexdigest()


@functools.lru_cache(maxsize=None)
def enki_version() -> str:
    """Enki's package version and a hash of its library: what makes Enki's digits."""
    _, lib = find_enki()
    version = 'unknown'
    if shutil.which('dpkg-query'):
        out = subprocess.run(['dpkg-query', '-W', '-f', '${Version}', 'libenki-dev'],
                             capture_output=True, text=True)
        if out.returncode == 0 and out.stdout.strip():
            version = out.stdout.strip()
    return f'{version}+{_digest(lib)[:12]}'


def binding_version() -> str:
    return _digest(SHIM_SOURCE)[:12]


def _cache_dir() -> Path:
    env = os.environ.get('SHEPHERD_ENKI_CACHE')
    return Path(env) if env else Path.home() / '.cache' / 'shepherd' / 'enki'


def _build(target: Path, include: Path, lib: Path) -> None:
    cxx = os.environ.get('CXX') or shutil.which('c++') or shutil.which('g++')
    if not cxx:
        raise ConfigError('engine=enki builds a small C++ binding of Enki and needs a C++ '
                          'compiler; install one: apt-get install g++')
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix='.so', dir=target.parent)
    os.close(fd)
    cmd = [cxx, '-O2', '-fPIC', '-shared', '-std=c++17', f'-I{include}', str(SHIM_SOURCE),
           '-o', tmp, f'-L{lib.parent}', f'-Wl,-rpath,{lib.parent}', '-lenki']
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        os.unlink(tmp)
        first = next((line for line in out.stderr.splitlines() if 'error' in line),
                     out.stderr.strip().splitlines()[-1] if out.stderr.strip() else '?')
        raise ConfigError(f'building the Enki binding failed ({" ".join(cmd[:2])} ...): {first}')
    os.replace(tmp, target)     # atomic: a concurrent build writes the same bytes


@functools.lru_cache(maxsize=None)
def library() -> ctypes.CDLL:
    """Load shepherd's Enki binding, building it first if its cached copy is missing."""
    include, lib = find_enki()
    target = _cache_dir() / f'libshepherd_enki-{binding_version()}-{_digest(lib)[:12]}.so'
    if not target.exists():
        _build(target, include, lib)
    so = ctypes.CDLL(str(target))
    vp, i, ul, d = ctypes.c_void_p, ctypes.c_int, ctypes.c_ulong, ctypes.c_double
    so.shepherd_enki_create.restype = vp
    so.shepherd_enki_create.argtypes = [i, i, _P, _P, _P, i, _P, ul]
    so.shepherd_enki_destroy.argtypes = [vp]
    so.shepherd_enki_set_speeds.argtypes = [vp, _P, d]
    so.shepherd_enki_set_goal.argtypes = [vp, d, d]
    so.shepherd_enki_step.argtypes = [vp, d, i, i]
    so.shepherd_enki_poses.argtypes = [vp, _P]
    so.shepherd_enki_cameras.argtypes = [vp, i, _P, _P]
    return so


def pointer(a) -> ctypes.POINTER:
    """Return a C double* to a C-contiguous float64 array (which must outlive the call)."""
    return a.ctypes.data_as(_P)


if __name__ == '__main__':      # scripts/setup: build the binding now if Enki is there
    try:
        library()
        print(f'Enki binding ready (Enki {enki_version()}, binding {binding_version()})')
    except ConfigError as exc:
        print(f'Enki binding not built: {exc}')
