"""The report's sweep sections: the calibration's uncertainty and the deviation map.

Both run the headline checks (``ampsphere_sim.sweep.paper.HeadlineTask``) through the sweep
engine on every local core, as runs of the demo (``SweepRun.execute`` writes the table and
its meta data into the run's folder, ``out/bags/<name>/table.csv`` and ``meta.json``), and
are analysed from those files like the bags, so ``ampsphere report`` re-renders them
without running anything.

* **Uncertainty**: the headline checks re-run over ``MC_SAMPLES`` Monte Carlo draws of the
  fitted coefficients from their linearised covariance (``paper.parameter_covariance``:
  s^2 (J^T J)^-1 of the calibration residuals; the one function to switch to the
  calibration's own standard errors), with the spread of each value.
* **Deviation map**: the headline checks over the grid ``paper.DEVIATION_GRID`` of the
  empirical coefficients (c_d_scale, c_traction) and the fin height, within the
  calibration's bounds: where Fig. 8a's sign (lighter ballast slower) and Fig. 12's bare
  time (about 12 s) hold together with Table 1 and the other checks.
"""

from dataclasses import dataclass
import io
import json
import math
from pathlib import Path
from typing import Dict, Optional, Tuple

from ampsphere_sim.model.params import default_params
from ampsphere_sim.sweep import engine, paper, table
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np

from .sections import Check, Experiment, new_figure, Section, to_png
from .series import Run
from .view import ALL_EXPERIMENTS as _BEFORE

GROUP = 'beyond'
MC_SAMPLES = 12
MC_SEED = 0
TABLE = 'table.csv'
META = 'meta.json'


@dataclass(frozen=True)
class SweepRun:
    """A sweep the report needs: ``kind`` 'uncertainty' or 'deviation_map'.

    ``grid`` (deviation map; default ``paper.DEVIATION_GRID``) as ``((name, values), ...)``;
    ``samples`` Monte Carlo draws; ``durations`` / ``fig8_s`` [s] the headline runs' lengths
    (shortened only in tests); ``workers`` local processes (None: every core).
    """

    name: str
    kind: str
    samples: int = MC_SAMPLES
    grid: Optional[Tuple[Tuple[str, Tuple[float, ...]], ...]] = None
    durations: Tuple[float, float, float] = paper.DURATIONS
    fig8_s: float = paper.FIG8_S
    workers: Optional[int] = None

    def execute(self, folder: str) -> dict:
        """Run the sweep; write ``table.csv`` and ``meta.json`` into ``folder``."""
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        task = paper.HeadlineTask(self.durations, self.fig8_s)
        meta = {'kind': self.kind, 'durations_s': list(self.durations), 'fig8_s': self.fig8_s}
        if self.kind == 'uncertainty':
            base = default_params()
            configs, steps = paper.jacobian_configs(base)
            res = engine.run(paper.ResidualTask(self.durations), configs, self.workers)
            cov = paper.parameter_covariance(res, steps)
            names = list(paper.COVARIED)
            meta.update(names=names, nominal=[getattr(base, n) for n in names],
                        stderr=cov['stderr'].tolist(), cov=cov['cov'].tolist(),
                        s2=cov['s2'], rank=cov['rank'], source=cov['source'],
                        samples=self.samples, seed=MC_SEED)
            configs = [dict(configs[0])] + paper.monte_carlo_configs(
                base, cov['cov'], self.samples, MC_SEED)
        elif self.kind == 'deviation_map':
            grid = dict(self.grid) if self.grid else paper.DEVIATION_GRID
            names = list(grid)
            meta.update(names=names, grid={k: list(v) for k, v in grid.items()})
            configs = paper.deviation_configs(grid)
        else:
            raise ValueError('SweepRun: unknown kind %r' % self.kind)
        rows = engine.run(task, configs, self.workers)
        cols = names + list(paper.HEADLINE) + ['holds_' + k for k in paper.HEADLINE] \
            + ['holds_all']
        table.write(rows, cols + ['error'], out / TABLE)
        (out / META).write_text(json.dumps(meta, indent=2) + '\n')
        return {'rows': len(rows)}


def _load(run: Run):
    folder = Path(run.path)
    try:
        meta = json.loads((folder / META).read_text())
        rows = table.read_csv(folder / TABLE)
    except (OSError, ValueError) as exc:
        raise ValueError('%s: no sweep table (%s)' % (folder, exc)) from None
    return meta, rows


def _flag(value) -> bool:
    return str(value) in ('True', '1', '1.0')


def _fmt(v: float) -> str:
    return 'never' if math.isinf(v) else ('%.4g' % v)


UNCERTAINTY_RUN = SweepRun('sweep_uncertainty', 'uncertainty')
DEVIATION_RUN = SweepRun('sweep_deviation_map', 'deviation_map')


def analyse_uncertainty(runs: Dict[str, Run]) -> Section:
    """Return the Uncertainty section: each headline value's Monte Carlo spread."""
    meta, rows = _load(runs[UNCERTAINTY_RUN.name])
    nominal, draws = rows[0], rows[1:]
    checks, spreads = [], {}
    fig, axes = new_figure(1, len(paper.HEADLINE), size=(2.0 * len(paper.HEADLINE), 3.2))
    for ax, (key, (what, ref, unit, lo, hi)) in zip(axes[0], paper.HEADLINE.items()):
        s = paper.spread(draws, key)
        values = np.array([r[key] for r in draws], dtype=float)
        finite = values[np.isfinite(values)]
        ax.plot(np.zeros(finite.size) + np.random.default_rng(0).uniform(-0.2, 0.2,
                                                                           finite.size),
                finite, '.', alpha=0.6)
        ax.axhspan(lo, min(hi, np.nanmax(np.append(finite, lo)) * 1.2 if math.isinf(hi)
                           else hi), color='green', alpha=0.12)
        if math.isfinite(nominal[key]):
            ax.axhline(nominal[key], color='k', lw=1)
        ax.set_title(key, fontsize=8)
        ax.set_xticks([])
        ax.set_ylabel(unit, fontsize=8)
        # The mean of the finite draws, or 'never' when most draws never get there.
        value = s['mean'] if s['finite'] >= 0.5 * s['n'] else math.inf
        quantity = (f'{what}: Monte Carlo mean (std {_fmt(s["std"])}, 5-95 % '
                    f'{_fmt(s["p5"])}..{_fmt(s["p95"])}; {int(s["finite"])} of {int(s["n"])} '
                    f'finite; {s["in_tolerance"]:.0%} in tolerance; nominal '
                    f'{_fmt(nominal[key])})')
        if paper.holds(key, value):
            known = ''
        elif not paper.holds(key, nominal[key]):
            known = 'the nominal model misses it too (docs/model.md, Paper value vs model value)'
        else:
            known = ('the draws spread it beyond the tolerance: five targets leave c_traction '
                     'and fin_height undetermined (docs/model.md, parameter uncertainty)')
        checks.append(Check('Uncertainty', quantity, ref, value, unit, lo, hi,
                            "the report's tolerance", deviation=known))
        spreads.update({f'{key}_mean': s['mean'], f'{key}_std': s['std'],
                        f'{key}_p5': s['p5'], f'{key}_p95': s['p95']})
    se = ', '.join(f'{n} = {v:.4g} +- {e:.2g}' for n, v, e in
                   zip(meta['names'], meta['nominal'], meta['stderr']))
    text = (f'The headline checks re-run over {len(draws)} Monte Carlo draws (seed '
            f'{meta["seed"]}) of the fitted coefficients from their covariance, '
            f'{meta["source"]} (s^2 = {meta["s2"]:.3g}, rank {meta["rank"]}): {se}. Draws are '
            "clipped to the calibration's bounds (c_traction sits on its upper bound 0.5, so "
            'half its draws are clipped there); c_d_scale is held by the calibration and not '
            'varied. Each value: the Monte Carlo mean (the check), its standard deviation '
            'and 5-95 % interval, and the share of draws inside the tolerance. Runs: '
            'full throttle through the ESC ramp on a full battery, '
            f'{"/".join("%g" % d for d in meta["durations_s"])} s on land / water with fins '
            f'/ bare, and Fig. 8a as in its section ({meta["fig8_s"]:g} s, tau_l = 0.4 N m). '
            'Dots: the draws; black line: the nominal model; green: the tolerance.')
    return Section('Uncertainty', "Uncertainty: the headline checks over the calibration's "
                   'parameter uncertainty', text,
                   [('Headline values of the Monte Carlo draws.', to_png(fig))], checks,
                   spreads, group=GROUP)


def analyse_deviation_map(runs: Dict[str, Run]) -> Section:
    """Return the Deviation map section: where the two deviations would disappear."""
    meta, rows = _load(runs[DEVIATION_RUN.name])
    names, grid = meta['names'], meta['grid']
    both = [r for r in rows if _flag(r['holds_fig8a_ratio']) and _flag(r['holds_t_bare_0_4'])]
    every = [r for r in rows if _flag(r['holds_all'])]
    n8 = sum(_flag(r['holds_fig8a_ratio']) for r in rows)
    n12 = sum(_flag(r['holds_t_bare_0_4']) for r in rows)
    fig = _map_figure(rows, names, grid)
    where = '; '.join(', '.join(f'{n} = {r[n]:.3g}' for n in names) for r in every) or 'none'
    text = ("The report's two documented deviations, <b>Fig. 8a's sign</b> (the paper's "
            'lighter ballast is slower; here it is faster: it floats higher and meets less '
            "drag) and <b>Fig. 12's times</b> (the bare shell reaches 0.4 m/s in about 12 s; "
            'here the drive that climbs caps the water speed below 0.4 m/s), put to the test: '
            f'the headline checks over {len(rows)} configurations of '
            + ', '.join(f'{n} in {min(grid[n]):g}..{max(grid[n]):g} ({len(grid[n])} values)'
                        for n in names)
            + " (the calibration's bounds), the other parameters the shipped defaults. "
            f"Fig. 8a's sign holds in {n8}, Fig. 12's bare time in {n12}, both in "
            f'{len(both)}, all {len(paper.HEADLINE)} checks (Table 1, Fig. 12, Fig. 8a) in '
            f'{len(every)}: {where}. '
            + ('No region of these bounded ranges removes both deviations together with '
               'Table 1: the map is the evidence that they are properties of the model (the '
               'stiff drive and the immersion-dependent drag), not of a calibration choice.'
               if not every else 'Such a region exists: a calibration there would remove '
               'the deviations (see the configurations named).'))
    check = Check('Deviation map', 'configurations where every headline check holds '
                  "(Fig. 8a's sign and Fig. 12's bare time among them)",
                  'a region, or the map as evidence', float(len(every)), '-', 1.0, math.inf,
                  '>= 1', source='project',
                  deviation='' if every else 'none in the bounded ranges: the map is the '
                  'evidence (docs/model.md, Both deviations put to the test)')
    return Section('Deviation map', 'Deviation map: where Fig. 8a and Fig. 12 would hold', text,
                   [('Number of the headline checks holding over the grid '
                     "(8: Fig. 8a's sign holds, T: Fig. 12's bare time holds).", fig)],
                   [check], {'configs': float(len(rows)), 'fig8a_sign_holds': float(n8),
                             'fig12_bare_time_holds': float(n12), 'all_hold': float(len(every))},
                   group=GROUP)


def _map_figure(rows, names, grid) -> bytes:
    """Heat maps of the checks holding: the first two names as axes, a panel per third."""
    x_name, y_name = names[0], names[1] if len(names) > 1 else names[0]
    panels = grid[names[2]] if len(names) > 2 else [None]
    fig = Figure(figsize=(3.6 * len(panels) + 0.8, 3.2), dpi=100, layout='constrained')
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(panels), squeeze=False)
    xs, ys = grid[x_name], grid[y_name]
    for ax, value in zip(axes[0], panels):
        counts = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            if value is not None and r[names[2]] != value:
                continue
            i, j = ys.index(r[y_name]), xs.index(r[x_name])
            counts[i, j] = sum(_flag(r['holds_' + k]) for k in paper.HEADLINE)
            mark = ('8' if _flag(r['holds_fig8a_ratio']) else '') + \
                ('T' if _flag(r['holds_t_bare_0_4']) else '')
            if mark:
                ax.text(j, i, mark, ha='center', va='center', color='white', fontsize=9)
        image = ax.imshow(counts, origin='lower', vmin=0, vmax=len(paper.HEADLINE),
                          cmap='viridis', aspect='auto')
        ax.set_xticks(range(len(xs)), ['%g' % v for v in xs], fontsize=7)
        ax.set_yticks(range(len(ys)), ['%g' % v for v in ys], fontsize=7)
        ax.set_xlabel(x_name)
        ax.set_ylabel(y_name)
        if value is not None:
            ax.set_title('%s = %g' % (names[2], value), fontsize=9)
    fig.colorbar(image, ax=list(axes[0]), shrink=0.8, label='checks holding')
    buf = io.BytesIO()  # constrained layout makes room for the colour bar (tight_layout cannot)
    fig.savefig(buf, format='png')
    return buf.getvalue()


SWEEP_EXPERIMENTS = (
    Experiment('Uncertainty', "headline checks over the calibration's uncertainty",
               (UNCERTAINTY_RUN,), analyse_uncertainty),
    Experiment('Deviation map', "where Fig. 8a's sign and Fig. 12's bare time would hold",
               (DEVIATION_RUN,), analyse_deviation_map),
)
ALL_EXPERIMENTS = tuple(_BEFORE) + SWEEP_EXPERIMENTS
