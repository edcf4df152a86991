"""The AkSen image as the real library links it: the library's file holds main(), so SDCC writes
the interrupt table from the library's module, which knows nothing of our serial interrupt. The
serial vector (0x0023) must be in the image whichever module holds main() and in either link
order; the stand-in and the real-library builds never share a name; a wrong AKSEN_LIB is named.
Needs sdcc (CI installs it)."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from aksen_bridge.firmware import FIRMWARE_DIR, STANDIN_IMAGE, build, require_tool
from aksen_bridge.firmware.ihx import (
    SERIAL_VECTOR,
    jump_target,
    read_ihx,
    read_map_symbols,
    vector_problems,
)

pytestmark = [pytest.mark.needs_sdcc, pytest.mark.parallel_safe]

STANDIN = STANDIN_IMAGE.parent
OURS = ("board_aksen", "serial", "crc16", "frame", "command", "core")
LINK_FLAGS = ("-mmcs51", "--model-large", "--stack-auto", "--data-loc", "0x18")


@pytest.fixture(scope="module")
def standin_build() -> Path:
    return build("aksen-standin")


def _link(work: Path, modules: list[Path]) -> Path:
    """Link copies of ``modules`` (their listings beside them) in this order into work/."""
    work.mkdir(parents=True, exist_ok=True)
    names = []
    for rel in modules:
        shutil.copy(rel, work / rel.name)
        listing = rel.with_suffix(".lst")
        (work / listing.name).write_bytes(listing.read_bytes() if listing.exists() else b"")
        names.append(rel.name)
    sdcc = require_tool("sdcc", "linking the AkSen image")
    result = subprocess.run([sdcc, *LINK_FLAGS, "-o", "image.ihx", *names], cwd=work,
                            capture_output=True, text=True, check=False)  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    return work / "image.ihx"


def _isr_in_listing(work: Path) -> int:
    """Where the linker put serial_isr, by the updated listing of serial.c (serial.rst)."""
    text = (work / "serial.rst").read_text(encoding="ascii", errors="replace")
    match = re.search(r"^\s+([0-9A-F]{6})\s+\d+\s+_serial_isr:", text, re.MULTILINE)
    assert match, "no _serial_isr label in serial.rst"
    return int(match.group(1), 16)


def _link_in_order(standin: Path, work: Path, *, library_first: bool, vector: bool) -> Path:
    """The stand-in library and our objects (with or without serial_vector.asm), linked with
    the library first or last."""
    library = standin / "lib" / "AkSen.rel"
    ours = [standin / f"{name}.rel" for name in OURS]
    if vector:
        ours.append(standin / "serial_vector.rel")
    return _link(work, [library, *ours] if library_first else [*ours, library])


def test_the_standin_library_holds_main_as_the_real_one_does(standin_build: Path) -> None:
    library = (standin_build / "lib" / "AkSen.rel").read_text(encoding="ascii", errors="replace")
    assert re.search(r"^S _main Def", library, re.MULTILINE)
    for name in OURS:
        ours = (standin_build / f"{name}.rel").read_text(encoding="ascii", errors="replace")
        assert not re.search(r"^S _main Def", ours, re.MULTILINE), name


@pytest.mark.parametrize("library_first", [True, False], ids=["library-first", "library-last"])
def test_without_the_hand_placed_vector_nothing_jumps_to_the_serial_isr(
    standin_build: Path, tmp_path: Path, library_first: bool
) -> None:
    """The bug this build fixes: the library's main module writes the table, ours is absent."""
    ihx = _link_in_order(standin_build, tmp_path, library_first=library_first, vector=False)
    image = read_ihx(ihx)
    assert jump_target(image, SERIAL_VECTOR) is None
    problems = vector_problems(image, read_map_symbols(ihx.with_suffix(".map")))
    assert problems == [f"no LJMP at the serial interrupt vector 0x0023 "
                        f"(0x{image[SERIAL_VECTOR]:02X} there)"]  # fmt: skip


@pytest.mark.parametrize("library_first", [True, False], ids=["library-first", "library-last"])
def test_the_serial_vector_jumps_to_the_isr_in_either_link_order(
    standin_build: Path, tmp_path: Path, library_first: bool
) -> None:
    ihx = _link_in_order(standin_build, tmp_path, library_first=library_first, vector=True)
    image = read_ihx(ihx)
    symbols = read_map_symbols(ihx.with_suffix(".map"))
    assert image[SERIAL_VECTOR] == 0x02  # LJMP
    isr = jump_target(image, SERIAL_VECTOR)
    assert isr == symbols["_serial_isr"] == _isr_in_listing(tmp_path)
    assert vector_problems(image, symbols) == []
    # The library's own table still works: reset and its timer 0 interrupt.
    assert jump_target(image, 0x0000) == symbols["__sdcc_gsinit_startup"]
    assert jump_target(image, 0x000B) == symbols["_standin_timer0"]


def test_make_aksen_standin_is_checked_and_not_named_like_a_flashable_image(
    standin_build: Path,
) -> None:
    assert STANDIN_IMAGE.exists() and "do-not-flash" in STANDIN_IMAGE.name
    assert not (standin_build / "aksen.ihx").exists()
    image = read_ihx(STANDIN_IMAGE)
    assert vector_problems(image, read_map_symbols(STANDIN_IMAGE.with_suffix(".map"))) == []


def _library(root: Path, rel: Path) -> Path:
    """An AkSen library directory laid out as the real one: stub/AkSen.rel, include/*.h."""
    (root / "stub").mkdir(parents=True)
    shutil.copy(rel, root / "stub" / "AkSen.rel")
    shutil.copytree(FIRMWARE_DIR / "aksen" / "standin" / "include", root / "include")
    return root


def test_the_library_build_links_and_rebuilds_when_aksen_lib_changes(
    standin_build: Path, tmp_path: Path
) -> None:
    out = tmp_path / "build"  # never firmware_stub/build/aksen: no stand-in image may look real
    first = _library(tmp_path / "lib1", standin_build / "lib" / "AkSen.rel")
    build("aksen", {"AKSEN_LIB": str(first), "BUILD": str(out)})
    ihx = out / "aksen" / "aksen.ihx"
    image = read_ihx(ihx)
    assert vector_problems(image, read_map_symbols(ihx.with_suffix(".map"))) == []
    board = out / "aksen" / "board_aksen.rel"
    compiled = board.stat().st_mtime_ns
    build("aksen", {"AKSEN_LIB": str(first), "BUILD": str(out)})
    assert board.stat().st_mtime_ns == compiled, "rebuilt with the same library"
    second = shutil.copytree(first, tmp_path / "lib2")
    build("aksen", {"AKSEN_LIB": str(second), "BUILD": str(out)})
    assert board.stat().st_mtime_ns != compiled, "not rebuilt for another AKSEN_LIB"


def test_a_wrong_aksen_lib_names_the_missing_file(standin_build: Path, tmp_path: Path) -> None:
    out = str(tmp_path / "build")
    with pytest.raises(RuntimeError, match="AKSEN_LIB is not set"):
        build("aksen", {"BUILD": out})
    missing = tmp_path / "nowhere"
    with pytest.raises(RuntimeError, match=f"{missing}/stub/AkSen.rel not found"):
        build("aksen", {"AKSEN_LIB": str(missing), "BUILD": out})
    library = _library(tmp_path / "lib", standin_build / "lib" / "AkSen.rel")
    (library / "include" / "stub.h").unlink()
    with pytest.raises(RuntimeError, match=f"{library}/include/stub.h not found"):
        build("aksen", {"AKSEN_LIB": str(library), "BUILD": out})
    assert not (tmp_path / "build" / "aksen" / "aksen.ihx").exists()


def test_a_library_whose_own_table_covers_0x0023_is_refused(tmp_path: Path) -> None:
    """A library main module that knew interrupt 5 would write its table over 0x0023; the linker
    then moves that table away from 0x0000. The build must say so, not leave the image."""
    calls = (FIRMWARE_DIR / "aksen" / "standin" / "AkSen.c").read_text(encoding="ascii")
    source = tmp_path / "AkSen.c"
    source.write_text(calls + "void standin_timer2(void) __interrupt(5) {}\n", encoding="ascii")
    library = tmp_path / "lib"
    (library / "stub").mkdir(parents=True)
    shutil.copytree(FIRMWARE_DIR / "aksen" / "standin" / "include", library / "include")
    sdcc = require_tool("sdcc", "compiling a stand-in library")
    subprocess.run([sdcc, *LINK_FLAGS, "-I", str(library / "include"), "-c", str(source),
                    "-o", str(library / "stub" / "AkSen.rel")], check=True)  # fmt: skip
    out = tmp_path / "build"
    with pytest.raises(RuntimeError, match="no LJMP at the reset vector") as info:
        build("aksen", {"AKSEN_LIB": str(library), "BUILD": str(out)})
    assert "area HOME" in str(info.value)
    assert not (out / "aksen" / "aksen.ihx").exists()
