"""The washout algorithms, one module each, and the registry the command line reads its choices from."""
