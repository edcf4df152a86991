"""The compiled build (aksen_bridge/_compiled.py) is used only while it matches the sources: a
missing, foreign or stale build is refused with the reason, and nothing changes. Unasked, a fresh
build of the checkout runs and any other case is pure Python without a word; asked for
(AKSEN_BRIDGE_COMPILED=1 or a path), a refusal is said on stderr; 0 is pure Python always."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from aksen_bridge import _compiled

pytestmark = pytest.mark.parallel_safe


def _manifest(where: Path, module: str = "aksen_bridge.emulator.world", **fields: object) -> None:
    where.mkdir(parents=True, exist_ok=True)
    manifest = {
        "ext_suffix": _compiled._ext_suffix(),
        # No group library (aksen_bridge_fast__mypyc): under a build in use it is imported.
        "modules": {module: "emulator/world.so"},
        "sources": _compiled._sources(),
        **fields,
    }
    (where / "manifest.json").write_text(json.dumps(manifest))


def _refused(where: Path, capsys: pytest.CaptureFixture[str]) -> str:
    finders, was = list(sys.meta_path), _compiled.active()  # True under a build already in use
    assert _compiled.install(where) is False
    assert sys.meta_path == finders and _compiled.active() is was
    return capsys.readouterr().err


@pytest.fixture
def unasked(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[Path]:
    """AKSEN_BRIDGE_COMPILED unset and the checkout's build in ``tmp_path / "build"``; the
    import system and the module's state as they were, afterwards."""
    finders, state = list(sys.meta_path), (_compiled._active, _compiled._status)
    monkeypatch.delenv(_compiled.ENV, raising=False)
    monkeypatch.setattr(_compiled, "BUILD", tmp_path / "build")
    yield tmp_path / "build"
    sys.meta_path[:] = finders
    _compiled._active, _compiled._status = state


# A module nobody imports: a manifest naming it can be put in front for real (never loaded).
_UNUSED = "aksen_bridge.no_such_module"


def test_unasked_a_fresh_build_of_the_checkout_runs(unasked: Path) -> None:
    _manifest(unasked, module=_UNUSED)
    before = len(sys.meta_path)
    assert _compiled.install_from_env() is True
    assert len(sys.meta_path) == before + 1 and _compiled.active()
    assert _compiled.status() == f"compiled: 1 modules from {unasked}"
    assert sys.meta_path[0].find_spec(_UNUSED, None) is not None
    assert sys.meta_path[0].find_spec("aksen_bridge.pilot", None) is None  # nothing else


def test_unasked_no_build_or_a_stale_one_is_pure_python_without_a_word(
    unasked: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    finders = list(sys.meta_path)
    assert _compiled.install_from_env() is False
    assert _compiled.status().startswith("pure Python: ") and "holds no compiled build" in (
        _compiled.status()
    )
    sources = {**_compiled._sources(), "pilot/_steps.py": "0" * 64}  # edited after the build
    _manifest(unasked, module=_UNUSED, sources=sources)
    assert _compiled.install_from_env() is False
    assert "the sources changed since the build (pilot/_steps.py)" in _compiled.status()
    assert sys.meta_path == finders
    assert capsys.readouterr().err == ""


def test_zero_is_pure_python_even_with_a_fresh_build(
    unasked: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _manifest(unasked, module=_UNUSED)
    monkeypatch.setenv(_compiled.ENV, "0")
    finders = list(sys.meta_path)
    assert _compiled.install_from_env() is False
    assert sys.meta_path == finders
    assert _compiled.status() == f"pure Python: {_compiled.ENV}=0"


def test_no_build_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = _refused(tmp_path / "nothing", capsys)
    assert "holds no compiled build (make fast-lockstep builds one); running pure Python" in err


def test_a_build_for_another_python_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _manifest(tmp_path, ext_suffix=".cpython-39-x86_64-linux-gnu.so")
    assert "is for .cpython-39-x86_64-linux-gnu.so, not this Python" in _refused(tmp_path, capsys)


def test_a_build_of_other_sources_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sources = _compiled._sources()
    sources["emulator/world.py"] = "0" * 64  # as if world.py was edited after the build
    sources["gone.py"] = "0" * 64  # and a module was removed
    _manifest(tmp_path, sources=sources)
    err = _refused(tmp_path, capsys)
    assert "the sources changed since the build (emulator/world.py, gone.py)" in err
    assert "make fast-lockstep again; running pure Python" in err


def test_a_build_too_late_to_load_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import aksen_bridge.emulator.world  # noqa: F401  (imported as pure Python already)

    _manifest(tmp_path)
    assert "imported before the build could be put in front" in _refused(tmp_path, capsys)


def test_the_package_runs_pure_python_when_the_build_is_missing(tmp_path: Path) -> None:
    env = {**os.environ, _compiled.ENV: str(tmp_path / "nothing")}
    code = "import aksen_bridge._compiled as c, aksen_bridge.job; print(c.active())"
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert done.stdout.strip() == "False"
    assert "running pure Python" in done.stderr


_PROBE = """
import json, sys
import aksen_bridge._compiled as c
from aksen_bridge.protocol import _cobs, _crc
frames = [bytes.fromhex(h) for h in json.loads(sys.stdin.read())]
print(json.dumps({
    "active": c.active(),
    "files": [_cobs.__file__, _crc.__file__],
    "encoded": [_cobs.cobs_encode(f).hex() for f in frames],
    "crc": [_crc.crc16(f) for f in frames],
}))
"""


@pytest.mark.slow
@pytest.mark.filterwarnings(r"ignore:Support for .+ is still \*beta\*")  # setuptools' beta notice
def test_a_real_build_is_loaded_and_computes_what_the_sources_do(tmp_path: Path) -> None:
    """mypyc and the C compiler for real, on two small modules (the whole build takes about
    1.5 minutes): a process asked to use the build runs the compiled COBS and CRC, and they
    give the pure Python's bytes."""
    from aksen_bridge.protocol import _cobs, _crc

    where = tmp_path / "fast"
    _compiled.build(where, only=["protocol/_crc.py", "protocol/_cobs.py"])
    rng = __import__("random").Random(5)
    frames = [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40))) for _ in range(200)]
    frames += [b"\x00" * 30, b"\x01\x00\x02", bytes(range(1, 255))]
    env = {**os.environ, _compiled.ENV: str(where)}
    done = subprocess.run(
        [sys.executable, "-c", _PROBE], env=env, input=json.dumps([f.hex() for f in frames]),
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    seen = json.loads(done.stdout)
    assert seen["active"] is True, done.stderr
    assert all(file.endswith(_compiled._ext_suffix()) for file in seen["files"]), seen["files"]
    assert seen["encoded"] == [_cobs.cobs_encode(f).hex() for f in frames]
    assert seen["crc"] == [_crc.crc16(f) for f in frames]
    # Edited after the build: the next process says so and runs pure Python.
    manifest = json.loads((where / "manifest.json").read_text())
    manifest["sources"]["protocol/_cobs.py"] = "0" * 64
    (where / "manifest.json").write_text(json.dumps(manifest))
    again = subprocess.run(
        [sys.executable, "-c", _PROBE], env=env, input="[]",
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert json.loads(again.stdout)["active"] is False
    assert "the sources changed since the build (protocol/_cobs.py)" in again.stderr
