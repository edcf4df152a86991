"""Compiled copies of the lockstep's hot modules: used while every source is as it was when
they were built, pure Python otherwise.

``make fast-lockstep`` (``_compiled.build()``) compiles the modules in
``COMPILED`` and ``ALSO`` with mypyc into ``build/fast-lockstep/`` of the checkout, away from
the sources, so nothing ever sits beside a ``.py`` file to shadow it, and writes a manifest
with the SHA-256 of every ``.py`` file of the package. Importing ``aksen_bridge`` then puts a
finder in front of the import system that loads those modules from the build, if the build is
for this Python and every source still hashes as in the manifest. Every file counts, not only
the compiled ones: mypyc compiles a module against the types and constants of those it imports.

``AKSEN_BRIDGE_COMPILED`` in the environment chooses: unset, the checkout's build when it is
there and fresh, else pure Python without a word (an edited source makes the build stale; the
next ``make fast-lockstep`` takes it); ``0``, pure Python always; ``1`` (or the path of a
build), that build, or a line on stderr saying why not. ``status()`` says which ran and why.

A compiled module computes what its source does (the same float operations in the same
order): ``bench/lockstep_fingerprint.py`` finds lockstep runs equal either way. Compiled
classes cannot be patched (a test that replaces a method of one fails under the build).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import json
import os
import shutil
import sys
import sysconfig
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

__all__ = [
    "ALSO",
    "COMPILED",
    "ENV",
    "active",
    "build",
    "install",
    "install_from_env",
    "status",
]

ENV = "AKSEN_BRIDGE_COMPILED"
PACKAGE = Path(__file__).resolve().parent
BUILD = PACKAGE.parent / "build" / "fast-lockstep"
_MANIFEST = "manifest.json"
_GROUP = "aksen_bridge_fast"  # the shared library's module name (mypyc's group)

# What a lockstep run spends its time in (docs/benchmarks.md): the host end and its framing,
# the board, the wire, the world, the audit, the direct driver and its control loop. Not
# compiled: protocol/_messages (mypyc makes the ClassVars a message dataclass inherits into
# fields), link/link.py (mypyc has no async generators) and job/drive.py (its coroutines, below).
COMPILED = (
    "protocol/_board.py",
    "protocol/_cobs.py",
    "protocol/_crc.py",
    "protocol/_cycle.py",
    "protocol/_framing.py",
    "protocol/_host.py",
    "protocol/_host_types.py",
    "protocol/_legacy.py",
    "protocol/_noise.py",
    "protocol/_pacing.py",
    "protocol/_replay.py",
    "protocol/_rtt.py",
    "protocol/_split.py",
    "emulator/audit.py",
    "emulator/emulated_board.py",
    "emulator/geometry.py",
    "emulator/machine.py",
    "emulator/robot.py",
    "emulator/sensors.py",
    "emulator/uart.py",
    "emulator/world.py",
    "job/control_loop.py",
    "job/link_health.py",
    "job/lockstep.py",
    "link/report.py",
)
# Compiled too while mypyc takes them: the pilot, whose code is not kept with this build in
# mind (when it stops compiling, the build goes on without it). Left out: pilot/config.py and
# pilot/_lossy.py (pydantic models, which mypyc 2.4 compiles to C that does not build) and
# job/drive.py (compiled, its coroutines end the asyncio lockstep's drive in a CancelledError).
ALSO = (
    "pilot/_bound.py",
    "pilot/_commands.py",
    "pilot/_display.py",
    "pilot/_motion.py",
    "pilot/_pilot.py",
    "pilot/_steps.py",
    "pilot/_types.py",
    "pilot/_view.py",
)

_active = False
_status = "pure Python: no build was looked for"


def active() -> bool:
    """Whether this process runs the compiled modules."""
    return _active


def status() -> str:
    """Which modules this process runs, and why: for benchmarks and reports."""
    return _status


def _sources() -> dict[str, str]:
    return {
        str(path.relative_to(PACKAGE)): hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(PACKAGE.rglob("*.py"))
    }


def _ext_suffix() -> str:
    return str(sysconfig.get_config_var("EXT_SUFFIX"))


class _Finder(importlib.abc.MetaPathFinder):
    """Finds the compiled modules in the build, and nothing else."""

    def __init__(self, files: dict[str, Path]) -> None:
        self._files = files

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        file = self._files.get(fullname)
        if file is None:
            return None
        loader = importlib.machinery.ExtensionFileLoader(fullname, str(file))
        return importlib.util.spec_from_file_location(fullname, file, loader=loader)


def install(where: Path = BUILD, *, quiet: bool = False) -> bool:
    """Load the compiled modules from ``where`` from now on, if it holds a build of exactly
    these sources for this Python; otherwise say why on stderr (``quiet``: only in
    ``status()``). True when installed."""
    global _active, _status
    manifest = _usable(where)
    if isinstance(manifest, str):
        _status = f"pure Python: {manifest}"
        if not quiet:
            sys.stderr.write(f"aksen-bridge: {ENV} is set, but {manifest}; running pure Python\n")
        return False
    files = {name: where / file for name, file in manifest["modules"].items()}
    sys.meta_path.insert(0, _Finder(files))
    _active = True
    compiled = [name for name in files if not name.endswith("__mypyc")]  # the group library
    _status = f"compiled: {len(compiled)} modules from {where}"
    return True


def _usable(where: Path) -> dict[str, Any] | str:
    """The manifest of the build in ``where`` if it can be used now, else why not."""
    try:
        manifest: dict[str, Any] = json.loads((where / _MANIFEST).read_text())
    except (OSError, ValueError):
        return f"{where} holds no compiled build (make fast-lockstep builds one)"
    if manifest.get("ext_suffix") != _ext_suffix():
        return f"the build in {where} is for {manifest.get('ext_suffix')}, not this Python"
    built: dict[str, str] = manifest.get("sources", {})
    now = _sources()
    if built != now:
        changed = sorted(name for name in set(built) | set(now) if built.get(name) != now.get(name))
        shown = ", ".join(changed[:3]) + (" ..." if len(changed) > 3 else "")
        return f"the sources changed since the build ({shown}): make fast-lockstep again"
    if any(name in sys.modules for name in manifest["modules"]):
        return "the modules were imported before the build could be put in front"
    return manifest


def install_from_env() -> bool:
    """What ``AKSEN_BRIDGE_COMPILED`` asks for (the module's docstring), when the package is
    imported; True when the compiled modules run."""
    global _status
    value = os.environ.get(ENV, "")
    if value == "0":
        _status = f"pure Python: {ENV}=0"
        return False
    if value == "":
        return install(BUILD, quiet=True)
    return install(BUILD if value == "1" else Path(value))


def _module_name(source: str) -> str:
    return "aksen_bridge." + source.removesuffix(".py").replace("/", ".")


def _compile(sources: Sequence[str], work: Path) -> None:
    """mypyc and the C compiler, into ``work/lib``; SystemExit when either fails."""
    from mypyc.build import mypycify

    setuptools: Any = importlib.import_module("setuptools")  # untyped
    shutil.rmtree(work, ignore_errors=True)
    cwd = Path.cwd()
    os.chdir(PACKAGE.parent)  # mypycify names modules by their paths; pyproject's mypy options
    try:
        modules = mypycify(
            [f"aksen_bridge/{source}" for source in sources],
            target_dir=str(work / "c"),
            group_name=_GROUP,
        )
        setuptools.setup(
            name="aksen-bridge-fast-lockstep",
            ext_modules=modules,
            script_args=["build_ext", "--build-lib", str(work / "lib"), "--build-temp",
                         str(work / "obj")],
        )  # fmt: skip
    finally:
        os.chdir(cwd)


def build(where: Path = BUILD, only: Sequence[str] | None = None) -> None:
    """Compile ``COMPILED`` and ``ALSO`` (or, when those fail, ``COMPILED`` alone; or just
    ``only``, the test's small build) into ``where``, replacing what was there. Needs mypyc
    (the test extras' mypy) and a C compiler."""
    before = _sources()
    work = where.with_name(where.name + ".tmp")
    if only is not None:
        chosen = list(only)
        _compile(chosen, work)
    else:
        chosen = [*COMPILED, *(source for source in ALSO if source in before)]
        try:
            _compile(chosen, work)
        except (SystemExit, Exception) as exc:  # mypyc reports a module it cannot take so
            sys.stderr.write(f"with {', '.join(ALSO)}: {exc}; building without them\n")
            chosen = list(COMPILED)
            _compile(chosen, work)
    if _sources() != before:
        raise SystemExit("the sources changed during the build: run it again")
    suffix = _ext_suffix()
    files = {_module_name(source): f"{source.removesuffix('.py')}{suffix}" for source in chosen}
    files[f"{_GROUP}__mypyc"] = f"{_GROUP}__mypyc{suffix}"
    out = work / "out"
    for name, file in files.items():
        inside = "aksen_bridge/" if name.startswith("aksen_bridge.") else ""
        (out / file).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(work / "lib" / f"{inside}{file}", out / file)
    manifest = {"ext_suffix": suffix, "modules": files, "sources": before}
    (out / _MANIFEST).write_text(json.dumps(manifest, indent=1, sort_keys=True))
    shutil.rmtree(where, ignore_errors=True)
    out.rename(where)
    shutil.rmtree(work, ignore_errors=True)
    how = "this checkout runs them" if where == BUILD else f"{ENV}={where} runs them"
    print(f"compiled {len(chosen)} modules into {where}; {how} while the sources stay as built")
