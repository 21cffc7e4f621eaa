"""``python -m pipeline.cli``: the robocue command. Guarded: a process the command spawns
(the 3-D view's) imports this module as its main one and must not run the command again."""

import sys

from pipeline.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
