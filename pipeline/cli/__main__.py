"""``python -m pipeline.cli``: the robocue command (guarded, as a main module should be:
the 3-D view's process is spawned by multiprocessing)."""

import sys

from pipeline.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
