"""A run database damaged in the middle (its header and schema intact, pages in between
overwritten): every command that reads or writes it says so on one line naming the file
(exit 2), and nothing is written into it."""

import random
import shutil

import pytest

from tests.pipeline.cli.runner import assert_one_line_error, robocue
from tests.pipeline.view.recorded import record

pytestmark = pytest.mark.jsbsim


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Four seconds through the chain in this process, with the motion tables."""
    path = tmp_path_factory.mktemp("recorded") / "run.db"
    record(path, seconds=4.0)
    return path


@pytest.fixture
def damaged(recorded, tmp_path):
    """A copy of the recording with its middle third overwritten by bytes of a fixed seed."""
    path = tmp_path / "damaged.db"
    shutil.copy(recorded, path)
    size = path.stat().st_size
    garbage = random.Random(1).randbytes(size // 3)
    with open(path, "r+b") as handle:
        handle.seek(size // 3)
        handle.write(garbage)
    return path


@pytest.mark.parametrize("command", [
    ["view", "--no-browser", "--seconds", "1"],
    ["export", "--csv", "{out}/run.csv"],
    ["cue", "--out", "{out}/cues.csv"],
])
def test_reading_a_damaged_database_is_a_one_line_error(damaged, tmp_path, command):
    name, *options = command
    argv = [name, damaged, *(o.format(out=tmp_path) for o in options)]
    assert_one_line_error(robocue(*argv), 2, f"{damaged}: the run database is damaged")


def test_writing_into_a_damaged_database_is_refused_before_anything_flies(damaged):
    before = damaged.read_bytes()
    assert_one_line_error(robocue("fly", "landing-2a", "--out", damaged), 2,
                          f"{damaged}: the run database is damaged")
    assert damaged.read_bytes() == before


def test_the_recording_itself_reads(recorded, tmp_path):
    assert robocue("export", recorded, "--csv", tmp_path / "run.csv").returncode == 0
