# Sourced by tools/robocue and tools/test: creates the project's virtual
# environment in .venv on first use and refreshes it when pyproject.toml changes.
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
STAMP="$VENV/.robocue-installed"

_pick_python() {
    for candidate in python3.11 python3 python; do
        if command -v "$candidate" >/dev/null 2>&1 &&
           "$candidate" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
            echo "$candidate"
            return 0
        fi
    done
    echo "robocue: Python 3.11 or newer is needed and was not found" >&2
    return 1
}

if [ ! -x "$VENV/bin/python" ]; then
    PY="$(_pick_python)" || exit 1
    echo "robocue: creating the virtual environment in $VENV" >&2
    "$PY" -m venv "$VENV" || exit 1
fi
if [ ! -f "$STAMP" ] || [ "$ROOT/pyproject.toml" -nt "$STAMP" ]; then
    echo "robocue: installing robocue and its dependencies into $VENV (a few minutes the first time; pip's own lines follow)" >&2
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip >&2 || exit 1
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -e "$ROOT[all,test]" >&2 || exit 1
    touch "$STAMP"
fi
