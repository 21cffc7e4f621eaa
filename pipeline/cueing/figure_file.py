"""One way robocue writes a matplotlib figure to a PNG: titled, laid out, saved, closed."""

from __future__ import annotations

from pathlib import Path


def save_figure(figure, title: str, path: Path, dpi: int = 90) -> Path:
    """Titles ``figure``, lays it out, writes it to ``path`` at ``dpi`` and closes it (so a
    run of many figures does not hold them in memory); returns ``path``."""
    import matplotlib.pyplot as plt

    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(path, dpi=dpi)
    plt.close(figure)
    return path
