"""The evaluation's table: lines for the terminal, JSON rows, and an HTML page with the
fidelity measures of each cell (:mod:`pipeline.evaluate.batch`)."""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

from pipeline.evaluate.batch import CellResult


def rows(results: list[CellResult]) -> list[dict]:
    """One JSON object a cell, in the matrix's order."""
    return [r.to_json() for r in results]


def _ratio(measures: dict) -> str:
    ratio = measures.get("ratio_to_optimal")
    return "-" if ratio is None else f"{ratio:.2f}"


def lines(results: list[CellResult]) -> list[str]:
    """The table for a terminal: per cell its total sensed error (threshold units) and ratio
    to the optimal washout's, the judged channels' correlation, reversals, limit and margin
    counts, robot events, MPC frames braked; a failed cell with its error."""
    out = []
    for r in results:
        head = (f"{r.cell.flight.label:28} {r.cell.configuration:12} {r.cell.algorithm:11}")
        if r.measures is None:
            out.append(f"{head} FAILED: {r.error}")
            continue
        m = r.measures
        correlation = " ".join(f"{a} {c:.2f}" for a, c in m["correlation"].items())
        line = (f"{head} total {m['total_sensed_error']:7.3f} (x{_ratio(m)})  rho {correlation}"
                f"  reversals {sum(m['reversals'].values())}  limits {m['limit_violations']}"
                f"  margin {m['inside_collision_margin']}  robot events {m['robot_events']}")
        if m.get("mpc"):
            line += f"  braked {m['mpc']['braked']}"
        out.append(line)
    return out


def _plain(value):
    """JSON's null for NaN (a still channel's correlation), which JSON has no number for."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


def write_json(results: list[CellResult], path: Path) -> None:
    path.write_text(json.dumps(_plain(rows(results)), indent=2, allow_nan=False) + "\n")


_STYLE = ("body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
          "td,th{border:1px solid #bbb;padding:4px 8px;text-align:right}"
          "td.name,th{text-align:left}tr.failed td{background:#fdd}")


def write_html(results: list[CellResult], path: Path, title: str = "robocue evaluation") -> None:
    """A self-contained page: one row a cell with its measures (the delivered motion against
    the aircraft)."""
    channels = sorted({a for r in results if r.measures for a in r.measures["correlation"]})
    head = ["flight", "configuration", "algorithm", "total sensed error", "ratio to optimal",
            *(f"ρ {a}" for a in channels), "reversals", "limit violations",
            "inside the margin", "closest obstacle [m]", "robot events", "MPC braked", "error"]
    body = []
    for r in results:
        m = r.measures or {}
        cells = [r.cell.flight.label, r.cell.configuration, r.cell.algorithm]
        if m:
            cells += [f"{m['total_sensed_error']:.3f}", _ratio(m),
                      *(f"{m['correlation'][a]:.2f}" if a in m["correlation"] else ""
                        for a in channels),
                      str(sum(m["reversals"].values())), str(m["limit_violations"]),
                      str(m["inside_collision_margin"]), f"{m['closest_obstacle_m']:.3f}",
                      str(m["robot_events"]), str(m["mpc"]["braked"]) if m.get("mpc") else "",
                      ""]
        else:
            cells += [""] * (len(head) - 4) + [r.error or ""]
        tds = "".join(f'<td class="name">{html.escape(c)}</td>' if k < 3 or k == len(cells) - 1
                      else f"<td>{html.escape(c)}</td>" for k, c in enumerate(cells))
        body.append(f'<tr class="{"failed" if r.error else "ok"}">{tds}</tr>')
    ths = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    path.write_text(
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        f"<style>{_STYLE}</style></head><body><h1>{html.escape(title)}</h1>"
        "<p>Measured on the delivered motion (the robot stage's setpoints through forward "
        "kinematics and the vestibular model) against the aircraft; total sensed error in "
        "threshold units.</p>"
        f"<table><thead><tr>{ths}</tr></thead><tbody>{''.join(body)}</tbody></table>"
        "</body></html>\n")
