"""The paper's six experiments: their runs, their analysis from the bags, their checks.

Each experiment lists the runs it needs (graph missions through the whole electronics chain,
or headless model runs, as the paper ran its model alone), then turns the bags into figures
and checks. A check compares one simulated number with the paper's value (or, for the PID
loops, the project's target) inside a stated tolerance interval; a known deviation, explained
in docs/model.md, is reported as what it is, never bent into a pass.
"""

from typing import List, Sequence

from .drive_experiments import (
    analyse_fig10,
    analyse_fig12,
    analyse_table1,
    FIG10_RUNS,
    FIG12_RUNS,
    TABLE1_RUNS,
)
from .model_experiments import analyse_fig7, analyse_fig8, FIG7_RUNS, FIG8_RUNS
from .pid_experiment import analyse_pid, PID_RUNS
from .sections import Experiment

EXPERIMENTS: Sequence[Experiment] = (
    Experiment('Fig. 12', 'straight line on water, with and without fins', FIG12_RUNS,
               analyse_fig12),
    Experiment('Fig. 7', 'zero-state response of the model', FIG7_RUNS, analyse_fig7),
    Experiment('Fig. 8', 'steady speed against m_r and R_f (model)', FIG8_RUNS, analyse_fig8),
    Experiment('Fig. 10', 'curvilinear motion on land', FIG10_RUNS, analyse_fig10),
    Experiment('Table 1', 'speeds, endurance, range', TABLE1_RUNS, analyse_table1),
    Experiment('PID', 'speed and heading steps in AUTO', PID_RUNS, analyse_pid),
)


def unique_runs(experiments: Sequence[Experiment] = EXPERIMENTS) -> List[object]:
    """Every run the experiments need, once each, in order (graph runs share bring-ups)."""
    seen, runs = set(), []
    for exp in experiments:
        for run in exp.runs:
            if run.name not in seen:
                seen.add(run.name)
                runs.append(run)
    return runs
