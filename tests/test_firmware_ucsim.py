"""The uCsim build in s51: the exact 8051 code of the core, in the same conversation as the host
build. Needs sdcc and s51 (CI installs both); without them the test fails naming the tool."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from firmware_support import Talk, conversation, is_ack

from aksen_bridge.firmware import UcsimBoard, build
from aksen_bridge.protocol import Ping

BOOT_ID = 0x51A7

pytestmark = [pytest.mark.needs_sdcc, pytest.mark.needs_ucsim]


@pytest.fixture(scope="module")
def ucsim_image() -> None:
    build("ucsim")


@pytest.fixture
def ucsim_board(ucsim_image: None) -> Iterator[UcsimBoard]:
    with UcsimBoard(boot_id=BOOT_ID) as board:
        yield board


def test_conversation_in_s51(ucsim_board: UcsimBoard) -> None:
    talk = Talk(ucsim_board.write, ucsim_board.read)
    conversation(talk, ucsim_board, BOOT_ID, slack=3.0, real_clock=False)
    seq = talk.send(Ping())
    talk.expect(is_ack(seq), 3.0)
    assert ucsim_board.running
