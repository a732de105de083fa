"""What the report is made of: checks, sections, experiments, and the figures' canvas.

A check compares one simulated number with the paper's value (or, for the PID loops, the
project's target) inside a stated tolerance interval; a known deviation, explained in
docs/model.md, is reported as what it is, never bent into a pass.
"""

from dataclasses import dataclass, field
import io
import math
from typing import Callable, Dict, List, Tuple

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .series import Run

INF = math.inf


# A pass's worth: 'fitted' (ampsphere calibrate fitted the model to it, or it follows from
# fitted ones), 'configured' (a parameter sets it: ranges, timeouts, battery, PID gains).
ROLES = {'fitted': 'fitted target', 'configured': 'configured value',
         'prediction': 'prediction'}


@dataclass
class Check:
    """One number of the report against its reference.

    ``value`` is in ``unit`` (unit ``bool``: 0 / 1, shown no / yes); it passes when
    ``lo <= value <= hi``.
    ``deviation`` names a known, documented deviation of the model (empty if none).
    """

    experiment: str
    quantity: str
    reference: str
    value: float
    unit: str
    lo: float
    hi: float
    tolerance: str
    source: str = 'paper'
    deviation: str = ''
    role: str = 'prediction'

    def __post_init__(self):
        if self.role not in ROLES:
            raise ValueError('Check.role: one of %s, got %r' % (tuple(ROLES), self.role))

    @property
    def passed(self) -> bool:
        return bool(math.isfinite(self.value) and self.lo <= self.value <= self.hi)

    def as_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ('experiment', 'quantity', 'reference', 'value',
                                            'unit', 'lo', 'hi', 'tolerance', 'source',
                                            'deviation', 'role')}
        d['passed'] = self.passed
        return d


@dataclass
class Section:
    """What the report shows of one experiment."""

    label: str
    title: str
    text: str
    figures: List[Tuple[str, bytes]] = field(default_factory=list)
    checks: List[Check] = field(default_factory=list)
    metrics: Dict[str, float] = field(default_factory=dict)
    bags: List[str] = field(default_factory=list)
    group: str = 'paper'   # 'paper': the paper's experiments; 'beyond': the world (issue 11)


@dataclass(frozen=True)
class Experiment:
    label: str
    title: str
    runs: Tuple[object, ...]
    analyse: Callable[[Dict[str, Run]], Section]



# ---- figures ----------------------------------------------------------------------------------


def new_figure(rows=1, cols=1, size=(7.5, 3.6)):
    fig = Figure(figsize=size, dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False)
    return fig, axes


def to_png(fig) -> bytes:
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format='png')
    return buf.getvalue()


def label_axes(ax, xlabel, ylabel, legend=True):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize='small')
