"""The sweep's table (CSV, or Parquet for a ``.parquet`` path) and its plot.

One row per configuration, in the configurations' order; a column per swept parameter (its
value as run), a column per metric, and ``error`` (empty, or why the run diverged). CSV
floats are written with ``repr`` (shortest text that reads back to the same float), so a
table read back compares equal to the rows that were run. Parquet needs ``pyarrow``
(pinned in requirements.txt); without it a ``.parquet`` path fails with one line.
"""

import csv
import io
import math
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np


class TableError(ValueError):
    """The table cannot be written (one line naming the path)."""


def columns(params: Sequence[str], metrics: Sequence[str]) -> List[str]:
    """Column order: swept parameters, metrics, error."""
    return list(params) + list(metrics) + ['error']


def _text(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


def to_csv(rows: Sequence[Dict], cols: Sequence[str]) -> str:
    """Return the rows as CSV text (header line first)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator='\n')
    writer.writerow(cols)
    for row in rows:
        writer.writerow([_text(row.get(c, '')) for c in cols])
    return buf.getvalue()


def read_csv(path) -> List[Dict]:
    """Read a table written by :func:`write`; numbers back as float (text otherwise)."""
    def value(text):
        try:
            return float(text)
        except ValueError:
            return text
    with open(path, newline='', encoding='utf-8') as stream:
        return [{k: (v if k == 'error' else value(v)) for k, v in row.items()}
                for row in csv.DictReader(stream)]


def write(rows: Sequence[Dict], cols: Sequence[str], path) -> Path:
    """Write the table to ``path``: Parquet if it ends in .parquet, else CSV."""
    path = Path(path)
    try:
        if path.suffix.lower() == '.parquet':
            try:
                import pyarrow as pa
                import pyarrow.parquet as pq
            except ImportError:
                raise TableError('%s: Parquet needs pyarrow (pip install pyarrow, '
                                 'pinned in requirements.txt); or write a .csv' % path) from None
            data = {c: [row.get(c) for row in rows] for c in cols}
            pq.write_table(pa.table(data), str(path))
        else:
            path.write_text(to_csv(rows, cols), encoding='utf-8')
    except OSError as exc:
        raise TableError('%s: cannot write (%s)' % (path, exc.strerror or exc)) from None
    return path


def plot(rows: Sequence[Dict], params: Sequence[str], metrics: Sequence[str],
         units: Dict[str, str], title: str = '') -> bytes:
    """Return a PNG: each metric against the first swept parameter.

    With two or more swept parameters one line per value of the second (the others
    averaged over); with samples (many distinct values) a scatter.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = max(1, len(metrics))
    cols = min(3, n)
    rws = int(math.ceil(n / cols))
    fig = Figure(figsize=(4.2 * cols, 3.2 * rws), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rws, cols, squeeze=False).ravel()
    x_name = params[0] if params else None
    for ax, metric in zip(axes, metrics):
        _panel(ax, rows, x_name, params[1] if len(params) > 1 else None, metric)
        ax.set_xlabel(x_name or 'configuration')
        ax.set_ylabel('%s [%s]' % (metric, units.get(metric, '')))
        ax.grid(True, alpha=0.3)
    for ax in axes[len(metrics):]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format='png')
    return buf.getvalue()


def _mean(values) -> float:
    finite = [v for v in values if isinstance(v, float) and math.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def _panel(ax, rows, x_name, group_name, metric):
    if x_name is None:
        ax.plot(range(len(rows)), [r[metric] for r in rows], 'o')
        return
    xs = [r[x_name] for r in rows]
    if any(isinstance(x, str) for x in xs):
        labels = sorted(set(map(str, xs)))
        xs = [labels.index(str(x)) for x in xs]
        ax.set_xticks(range(len(labels)), labels)
    if len(set(xs)) > 12:
        ax.plot(xs, [r[metric] for r in rows], '.', alpha=0.6)
        return
    groups = sorted({r[group_name] for r in rows}, key=str) if group_name else [None]
    for g in groups:
        sub = [(x, r[metric]) for x, r in zip(xs, rows) if g is None or r[group_name] == g]
        keys = sorted({x for x, _ in sub})
        ys = [_mean([y for x, y in sub if x == k]) for k in keys]
        ax.plot(keys, ys, 'o-', label=None if g is None else '%s=%s' % (group_name, g))
    if group_name:
        ax.legend(fontsize=7)
