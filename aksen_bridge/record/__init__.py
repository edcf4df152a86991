"""The run record: one JSON object a line, written and flushed as a run goes, read back by
``replay`` and ``picture``. The emulator writes it from the board's side (with the world's
state), the job from the host's (with the pilot's decisions); on a real robot only the host's
side exists. docs/emulator.md, "The run record", lists the lines.

This room sits low (it needs only the protocol's frame splitter) so that the emulator, the job
and the tools at the table share one format without importing each other.
"""

from ._reader import RecordError, RunRecord
from ._writer import RECORD_VERSION, RecordWriter

__all__ = ["RECORD_VERSION", "RecordError", "RecordWriter", "RunRecord"]
