"""Motion cueing and the stage chain of robocue, and its command-line interface."""
