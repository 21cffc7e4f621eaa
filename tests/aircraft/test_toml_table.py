"""The shipped files with a user's file over them: any subset of their keys, nothing else."""

import pytest

SHIPPED = """\
# shipped
[a]
x = 1.0
y = [1, 2]
[a.inner]
z = "s"
[[b]]
k = 1
[[b]]
k = 2
"""


def _layered(tmp_path, user_text):
    from aircraft.errors import ConfigError
    from aircraft.toml_table import load_layered

    shipped = tmp_path / "shipped.toml"
    shipped.write_text(SHIPPED)
    user = None
    if user_text is not None:
        user = tmp_path / "user.toml"
        user.write_text(user_text)
    return load_layered(shipped, user, ConfigError), shipped


def test_a_user_file_sets_a_subset_and_the_shipped_file_holds_the_rest(tmp_path):
    root, _ = _layered(tmp_path, "[a.inner]\nz = \"mine\"\n[[b]]\nk = 9\n")
    a = root.table("a")
    assert a.number("x") == 1.0 and a.numbers("y", 2) == (1.0, 2.0)
    assert a.table("inner").string("z") == "mine"
    assert [t.integer("k", 0, 10) for t in root.tables("b")] == [9]  # arrays replace whole


def test_without_a_user_file_errors_name_the_shipped_file(tmp_path):
    from aircraft.errors import ConfigError

    root, shipped = _layered(tmp_path, None)
    with pytest.raises(ConfigError, match=f"^{shipped}:3: a.x"):
        root.table("a").number("x", 2.0, 3.0)


@pytest.mark.parametrize("user, message", [
    ("[a]\nw = 1\n", "user.toml: a.w: unknown key"),
    ("[c]\nw = 1\n", "user.toml: c: unknown key"),
    ("a = 1\n", "user.toml: a: expected a table"),
    ("[a\n", "user.toml:1: invalid TOML"),
])
def test_what_the_shipped_file_does_not_have_is_refused_naming_the_user_file(tmp_path, user,
                                                                             message):
    from aircraft.errors import ConfigError

    with pytest.raises(ConfigError, match=message):
        _layered(tmp_path, user)
