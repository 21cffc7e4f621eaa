"""TOML written back reads the same: the shipped link file through ``toml_text``."""

import tomllib

import pytest

from aircraft.toml_table import read_toml, toml_text
from robot.link.config import DEFAULT_LINK


def test_a_flat_file_written_back_reads_the_same(tmp_path):
    data, _ = read_toml(DEFAULT_LINK)
    data["egm"]["lockstep"] = True
    data["bridge"]["lead_s"] = 1e-05
    data["link"]["cell"] = 'a "quoted" cell ü'
    assert tomllib.loads(toml_text(data)) == data


def test_what_has_no_toml_form_is_refused():
    with pytest.raises(TypeError):
        toml_text({"t": {"k": object()}})
