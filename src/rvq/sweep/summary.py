"""Reading a sweep's results back: records, per-configuration summaries, and plots of them."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from rvq.errors import ConfigError
from rvq.stats import iqm, median_iqr
from rvq.sweep.jobs import canonical_json
from rvq.sweep.store import SweepFolder, checked_record, read_json


def load_results(out_dir: str | Path) -> list[dict[str, Any]]:
    """Every job record in ``out_dir``, by configuration (in spec order), then seed index.

    Records are as written by :func:`run_sweep`: ``id, experiment, params, seed_index,
    seed, status ("ok" / "error"), result, error, traceback``.
    """
    folder = SweepFolder(out_dir)
    order = {canonical_json(p): i for i, p in enumerate(folder.spec().get("configurations", []))}
    records = []
    for path in folder.record_paths():
        records.append(checked_record(read_json(path), path))
    # Configurations not in the spec cannot come from run_sweep; they sort last, not lost.
    records.sort(key=lambda r: (order.get(canonical_json(r["params"]), len(order)), r["seed_index"], r.get("id", "")))
    return records


def swept_parameters(configurations: list[dict[str, Any]]) -> list[str]:
    """Parameters whose value is not the same in every configuration, in order of appearance."""
    names = list(dict.fromkeys(name for params in configurations for name in params))
    return [n for n in names if len({canonical_json(p.get(n)) for p in configurations}) > 1]


def _metric_value(record: dict[str, Any], metric: str) -> float:
    result = record.get("result") or {}
    if metric not in result:
        available = ", ".join(sorted(result)) or "nothing"
        raise ConfigError(f"metric '{metric}' is not in the result of job {record.get('id')} (it has: {available})")
    value = result[metric]
    if value is None:
        # strict JSON writes NaN as null: a seed that never reached the goal has no step count
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"metric '{metric}' must be a number, job {record.get('id')} has {value!r}")
    return float(value)


def summarise(out_dir: str | Path, metric: str, by: list[str] | None = None) -> list[dict[str, Any]]:
    """One row per distinct value of the ``by`` parameters: the metric's spread over seeds.

    ``by`` defaults to the swept parameters (those that vary between configurations), so each
    row is one configuration; naming fewer parameters pools the others together with the
    seeds. A row holds the ``by`` values, ``metric``, ``runs`` (successful jobs with a finite
    value), ``failed`` (error records), ``nonfinite`` (NaN / infinite values, left out),
    ``iqm`` (Agarwal et al. 2021), ``median``, ``q25`` and ``q75``; statistics of a row
    without runs are NaN. Rows follow the order of the configurations in the spec.
    """
    folder = SweepFolder(out_dir)
    configurations = folder.spec().get("configurations", [])
    by = swept_parameters(configurations) if by is None else list(by)
    known = {name for params in configurations for name in params}
    unknown = [name for name in by if name not in known]
    if unknown:
        raise ConfigError(f"no configuration has parameter '{unknown[0]}' (parameters: {', '.join(sorted(known))})")
    groups: dict[str, dict[str, Any]] = {}
    for record in load_results(out_dir):
        values = {name: record["params"].get(name) for name in by}
        group = groups.setdefault(canonical_json(values), {"values": values, "scores": [], "failed": 0, "nonfinite": 0})
        if record["status"] != "ok":
            group["failed"] += 1
            continue
        score = _metric_value(record, metric)
        if math.isfinite(score):
            group["scores"].append(score)
        else:
            group["nonfinite"] += 1
    return [_row(group, metric) for group in groups.values()]


def _row(group: dict[str, Any], metric: str) -> dict[str, Any]:
    scores = group["scores"]
    if scores:
        median, q25, q75 = median_iqr(scores)
        centre = iqm(scores)
    else:
        median = q25 = q75 = centre = math.nan
    return {
        **group["values"],
        "metric": metric,
        "runs": len(scores),
        "failed": group["failed"],
        "nonfinite": group["nonfinite"],
        "iqm": centre,
        "median": median,
        "q25": q25,
        "q75": q75,
    }


def _axis_values(rows: list[dict[str, Any]], name: str) -> list[Any]:
    values = list({canonical_json(r[name]): r[name] for r in rows}.values())
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    return sorted(values) if numeric else values


def _check_columns(rows: list[dict[str, Any]], names: list[str]) -> None:
    if not rows:
        raise ConfigError("plot_summary: no rows to plot")
    for name in names:
        if any(name not in r for r in rows):
            raise ConfigError(f"plot_summary: column '{name}' is not in every row (columns: {', '.join(rows[0])})")


def plot_summary(rows: list[dict[str, Any]], x: str, y: str | None, metric: str, path: str | Path) -> Path:
    """Plot the ``metric`` column of :func:`summarise` rows (e.g. ``"iqm"``) and save it to ``path``.

    With ``y`` (a second parameter) a heatmap over ``x`` by ``y``; with ``y=None`` a line
    over ``x``, with the 25-75th percentile band when the rows carry ``q25`` / ``q75``.
    Each ``x`` (and ``y``) value must occur in one row only: summarise ``by=[x, y]``.
    """
    _check_columns(rows, [x, metric] + ([y] if y else []))
    # matplotlib is imported here, and without pyplot, so that importing rvq.sweep stays
    # cheap and plotting never touches a GUI backend or global figure state.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(6.4, 4.8), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    title = f"{metric} of {rows[0]['metric']}" if "metric" in rows[0] else metric
    if y is None:
        _line_plot(axes, rows, x, metric)
    else:
        _heatmap(figure, axes, rows, x, y, metric)
    axes.set_title(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=120)
    return path


def _cells(rows: list[dict[str, Any]], keys: list[str]) -> dict[str, dict[str, Any]]:
    cells: dict[str, dict[str, Any]] = {}
    for row in rows:
        key = canonical_json([row[k] for k in keys])
        if key in cells:
            raise ConfigError(f"plot_summary: several rows share {'/'.join(keys)} = {key}; summarise with by={keys}")
        cells[key] = row
    return cells


def _line_plot(axes: Any, rows: list[dict[str, Any]], x: str, metric: str) -> None:
    cells = _cells(rows, [x])
    xs = _axis_values(rows, x)
    ordered = [cells[canonical_json([v])] for v in xs]
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in xs)
    positions = xs if numeric else list(range(len(xs)))
    axes.plot(positions, [r[metric] for r in ordered], marker="o", label=metric)
    if all("q25" in r and "q75" in r for r in ordered):
        axes.fill_between(positions, [r["q25"] for r in ordered], [r["q75"] for r in ordered], alpha=0.25, label="25-75th percentile")
        axes.legend()
    if numeric and min(xs) > 0 and max(xs) / min(xs) >= 100:
        axes.set_xscale("log")  # learning rates and the like are swept over decades
    if not numeric:
        axes.set_xticks(positions, [str(v) for v in xs])
    axes.set_xlabel(x)
    axes.set_ylabel(metric)


def _heatmap(figure: Any, axes: Any, rows: list[dict[str, Any]], x: str, y: str, metric: str) -> None:
    cells = _cells(rows, [x, y])
    xs, ys = _axis_values(rows, x), _axis_values(rows, y)
    grid = np.full((len(ys), len(xs)), np.nan)
    for i, y_value in enumerate(ys):
        for j, x_value in enumerate(xs):
            row = cells.get(canonical_json([x_value, y_value]))
            if row is not None:
                grid[i, j] = row[metric]
    image = axes.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap="viridis")
    figure.colorbar(image, ax=axes, label=metric)
    axes.set_xticks(range(len(xs)), [str(v) for v in xs])
    axes.set_yticks(range(len(ys)), [str(v) for v in ys])
    axes.set_xlabel(x)
    axes.set_ylabel(y)
    if grid.size <= 400:  # numbers stay legible up to about 20 x 20 cells
        finite = grid[np.isfinite(grid)]
        middle = (finite.min() + finite.max()) / 2 if finite.size else 0.0
        for (i, j), value in np.ndenumerate(grid):
            if np.isfinite(value):
                colour = "black" if value > middle else "white"
                axes.text(j, i, f"{value:.3g}", ha="center", va="center", color=colour, fontsize=8)
            else:
                axes.text(j, i, "no runs", ha="center", va="center", color="grey", fontsize=8)
