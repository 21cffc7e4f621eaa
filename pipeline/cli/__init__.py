"""The robocue command line: one module per command family."""
