"""The washout as the thesis writes it: per channel, a matrix of transfer functions W_ij(s)
from aircraft input j to simulator input i (docs, cueing models: GA tuning), and the chromosome the genetic
algorithm tunes it with.

Channels and their inputs and outputs (the order of the LQR design):

- surge-pitch: inputs (q, ax), outputs (pitch rate, surge acceleration);
- sway-roll: inputs (p, ay), outputs (roll rate, sway acceleration);
- heave: input az, output heave acceleration; yaw: input r, output yaw rate.

Coefficients are stored in descending powers of s (the LQR design's denominators monic).
The chromosome multiplies every coefficient but the constant terms a0, b0 (a0′ = b0′ = 1:
the steady-state gain a0/b0 is kept); coefficients that are zero (the zeros at the origin
that make the washout return to neutral) stay zero and carry no gene. A filter file (TOML)
holds the coefficients; :func:`load_filter_set` validates it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aircraft.toml_table import Table, load_toml
from pipeline.cueing.washouts.base import CHANNELS
from pipeline.errors import CueingConfigError, FilterDesignError

INPUTS = {"surge-pitch": ("q", "ax"), "sway-roll": ("p", "ay"), "heave": ("az",), "yaw": ("r",)}
OUTPUTS = {"surge-pitch": ("pitch_rate", "surge_acceleration"),
           "sway-roll": ("roll_rate", "sway_acceleration"),
           "heave": ("heave_acceleration",), "yaw": ("yaw_rate",)}
ZERO = 1e-9
"""Coefficients smaller than this fraction of their polynomial's largest are exact zeros."""
FORMAT = 1


@dataclass(frozen=True)
class TransferFunction:
    """num/den in descending powers of s."""

    num: np.ndarray
    den: np.ndarray

    @property
    def stable(self) -> bool:
        if len(self.den) == 1:
            return True
        try:
            poles = np.roots(self.den)
        except np.linalg.LinAlgError:  # a companion matrix too extreme to factorise
            return False
        return bool(np.isfinite(poles).all() and np.all(poles.real < 0))


def _clean(poly: np.ndarray) -> np.ndarray:
    poly = np.trim_zeros(np.asarray(poly, dtype=float), "f")
    if poly.size == 0:
        return np.zeros(1)
    scale = np.abs(poly).max()
    return np.where(np.abs(poly) < ZERO * scale, 0.0, poly)


@dataclass(frozen=True)
class FilterSet:
    """W_ij per channel: ``filters[channel][i][j]``."""

    filters: dict[str, tuple[tuple[TransferFunction, ...], ...]]

    @classmethod
    def from_matrices(cls, matrices: dict[str, list[list[tuple[np.ndarray, np.ndarray]]]]) -> "FilterSet":
        filters = {}
        for channel in CHANNELS:
            rows = []
            for row in matrices[channel]:
                cells = []
                for num, den in row:
                    den = _clean(den)
                    num = _clean(num) / den[0]
                    cells.append(TransferFunction(num, den / den[0]))
                rows.append(tuple(cells))
            filters[channel] = tuple(rows)
        return cls(filters)

    @classmethod
    def from_optimal(cls, washout) -> "FilterSet":
        """The LQR optimal washout's W_ij (a :class:`pipeline.cueing.washouts.optimal.OptimalWashout`)."""
        return cls.from_matrices({ch: washout.transfer_matrix(ch) for ch in CHANNELS})

    def cells(self) -> list[tuple[str, int, int, TransferFunction]]:
        """Every W_ij as (channel, i, j, W), in the chromosome's order."""
        return [(channel, i, j, tf) for channel in CHANNELS
                for i, row in enumerate(self.filters[channel]) for j, tf in enumerate(row)]

    def gene_slots(self) -> list[tuple[int, str, int]]:
        """Per gene: (cell index, "num" or "den", coefficient index)."""
        slots = []
        for index, (_, _, _, tf) in enumerate(self.cells()):
            for part, poly in (("num", tf.num), ("den", tf.den)):
                # Every power of s but the constant term (the last, in descending order).
                slots.extend((index, part, k) for k in range(len(poly) - 1) if poly[k] != 0)
        return slots

    @property
    def genes(self) -> int:
        return len(self.gene_slots())

    def with_genes(self, genes: np.ndarray) -> "FilterSet":
        """The filter set with every tunable coefficient multiplied by its gene."""
        genes = np.asarray(genes, dtype=float)
        slots = self.gene_slots()
        if genes.shape != (len(slots),):
            raise FilterDesignError(f"expected {len(slots)} genes, got {genes.shape}")
        cells = self.cells()
        polys = [{"num": tf.num.copy(), "den": tf.den.copy()} for _, _, _, tf in cells]
        for gene, (index, part, k) in zip(genes, slots, strict=True):
            polys[index][part][k] *= gene
        filters: dict[str, list[list[TransferFunction]]] = {ch: [] for ch in CHANNELS}
        for (channel, i, _, _), poly in zip(cells, polys, strict=True):
            if len(filters[channel]) <= i:
                filters[channel].append([])
            filters[channel][i].append(TransferFunction(poly["num"], poly["den"]))
        return FilterSet({ch: tuple(tuple(row) for row in rows) for ch, rows in filters.items()})

    @property
    def stable(self) -> bool:
        return all(tf.stable for _, _, _, tf in self.cells())

    def to_toml(self, comment: str = "") -> str:
        lines = [f"# {line}" for line in comment.splitlines()] + [
            f"format = {FORMAT}", "# W_ij(s) = num/den, coefficients in descending powers of s.", ""]
        for channel, i, j, tf in self.cells():
            lines += ["[[filter]]", f'channel = "{channel}"',
                      f'output = "{OUTPUTS[channel][i]}"', f'input = "{INPUTS[channel][j]}"',
                      "num = [" + ", ".join(repr(float(v)) for v in tf.num) + "]",
                      "den = [" + ", ".join(repr(float(v)) for v in tf.den) + "]", ""]
        return "\n".join(lines)


def _polynomial(entry: Table, part: str) -> np.ndarray:
    value = entry.raw(part)
    if (not isinstance(value, list) or not value
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                       for v in value)):
        raise entry.error(part, "expected an array of finite numbers")
    return np.array(value, dtype=float)


def _transfer_function(entry: Table) -> TransferFunction:
    num, den = _polynomial(entry, "num"), _polynomial(entry, "den")
    if den[0] == 0 or len(num) > len(den):
        raise entry.error("den", "not a proper transfer function")
    with np.errstate(all="ignore"):
        tf = TransferFunction(num / den[0], den / den[0])
    # Coefficients spread over more than the floating-point range overflow or vanish when
    # the denominator is made monic; such a filter cannot be run.
    if not (np.isfinite(tf.num).all() and np.isfinite(tf.den).all()):
        raise entry.error("den", "the coefficients are not finite once the denominator is "
                          "made monic (their range exceeds floating point)")
    if not tf.stable:
        raise entry.error("den", "the filter is unstable (a pole in the right half-plane)")
    return tf


def load_filter_set(path: Path) -> FilterSet:
    """A filter file written by ``robocue tune``; a malformed, duplicated or unstable one
    raises :class:`CueingConfigError` naming the file and the entry (whether the set can run
    as a washout: :func:`pipeline.cueing.washouts.ga.load_tuned_filters`)."""
    root = load_toml(path, CueingConfigError)
    root.integer("format", FORMAT, FORMAT)
    found: dict[tuple[str, str, str], TransferFunction] = {}
    for entry in root.tables("filter"):
        channel = entry.string("channel")
        if channel not in CHANNELS:
            raise entry.error("channel", f"unknown channel '{channel}' (one of: "
                              f"{', '.join(CHANNELS)})")
        key = (channel, entry.string("output", OUTPUTS[channel]),
               entry.string("input", INPUTS[channel]))
        if key in found:
            raise entry.error("input", f"a second filter {key[0]} {key[2]} -> {key[1]}")
        found[key] = _transfer_function(entry)
        entry.finish()
    root.finish()
    filters = {}
    for channel in CHANNELS:
        rows = []
        for output in OUTPUTS[channel]:
            row = []
            for source in INPUTS[channel]:
                if (channel, output, source) not in found:
                    raise CueingConfigError(f"{path}: missing the filter {channel} {source} -> {output}")
                row.append(found[(channel, output, source)])
            rows.append(tuple(row))
        filters[channel] = tuple(rows)
    return FilterSet(filters)
