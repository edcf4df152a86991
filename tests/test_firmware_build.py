"""Building firmware_stub/ from two processes at once (two test workers, or a run beside the
tests): the second build of one tree waits until the first is done, instead of writing the same
objects at the same time."""

from __future__ import annotations

import fcntl
import threading
from pathlib import Path

import pytest

from aksen_bridge.firmware import build

pytestmark = pytest.mark.parallel_safe


def test_a_build_waits_while_another_holds_its_tree_then_builds(tmp_path: Path) -> None:
    tree = tmp_path / "build"
    tree.mkdir()
    outcome: list[Path | BaseException] = []

    def second_build() -> None:
        try:
            outcome.append(build("host", {"BUILD": str(tree)}))
        except BaseException as error:  # handed to the test's thread
            outcome.append(error)

    with (tree / ".make.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # a first build, still making the tree
        waiting = threading.Thread(target=second_build)
        waiting.start()
        # Unlocked, this build is done in about a second; held, it has not even started.
        waiting.join(timeout=5.0)
        assert waiting.is_alive() and not outcome
        assert not (tree / "host" / "aksen-host").exists()
    waiting.join(timeout=120.0)
    assert not waiting.is_alive()
    assert outcome == [tree / "host"], outcome
    assert (tree / "host" / "aksen-host").is_file()
