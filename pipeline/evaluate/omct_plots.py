"""Bode figures of an OMCT: one PNG per test, gain (log-log) and phase against frequency,
the cue and the delivered motion, with the fidelity boundaries at 1 rad/s drawn on the
direct tests."""

from __future__ import annotations

from pathlib import Path

from pipeline.cueing import omct
from pipeline.cueing.figure_file import save_figure
from pipeline.evaluate.omct import OmctResult


def plot_bode(result: OmctResult, out_dir: Path) -> list[Path]:
    """Writes ``omct-ALGO-TEST.png`` into ``out_dir`` for each test; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, points in result.tests.items():
        omega = [p.omega for p in points]
        fig, (gain_ax, phase_ax) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        series = [("cue", [p.cue for p in points], "tab:blue")]
        if all(p.delivered is not None for p in points):
            series.append(("delivered", [p.delivered for p in points], "tab:red"))
        for label, responses, color in series:
            gain_ax.loglog(omega, [max(r.gain, 1e-4) for r in responses], "o-", color=color,
                           label=label, ms=3)
            phase_ax.semilogx(omega, [r.phase_deg for r in responses], "o-", color=color, ms=3)
        if name in omct.DIRECT:
            for label, (gain, phase), marker in (("high", omct.HIGH, "s"),
                                                 ("medium", omct.MEDIUM, "^")):
                gain_ax.plot([1.0], [gain], "k" + marker, ms=4,
                             label=f"{label} at 1 rad/s: gain {gain:g}, |phase| {phase:g} deg")
                phase_ax.plot([1.0], [phase], "k" + marker, ms=4)
                phase_ax.plot([1.0], [-phase], "k" + marker, ms=4)
        gain_ax.set_ylabel("gain")
        phase_ax.set_ylabel("phase [deg]")
        phase_ax.set_xlabel("frequency [rad/s]")
        for ax in (gain_ax, phase_ax):
            ax.grid(True, which="both", alpha=0.3)
        gain_ax.legend(loc="lower left", fontsize=8)
        paths.append(save_figure(fig, f"OMCT {name}: {result.algorithm}",
                                 out_dir / f"omct-{result.algorithm}-{name}.png"))
    return paths
