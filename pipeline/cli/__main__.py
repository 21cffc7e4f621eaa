"""``python -m pipeline.cli``: the robocue command."""

import sys

from pipeline.cli.main import main

sys.exit(main())
