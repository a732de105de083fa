"""``out/report.html``: one self-contained page (images embedded, no external resource).

A summary verdict table (each paper value, the simulated value, the tolerance, pass / fail),
one section per experiment with its figures and checks, and the benchmark table from
``out/bench.json``. ``report.json`` beside it holds the same numbers for tests and scripts.
"""

import base64
import html
import json
import math
import re
from typing import Iterable, List, Mapping, Optional, Sequence

from .sections import Check, ROLES, Section

# The benchmark figures the report shows first, in this order (others follow).
BENCH_HEADLINE = ('model_rtf', 'model_rtf_beach', 'model_rtf_waves', 'model_rtf_reference',
                  'graph_rtf_fast',
                  'teleop_latency_p50_ms', 'teleop_latency_p99_ms', 'rclpy_roundtrip_p50_ms',
                  'rclpy_roundtrip_p99_ms', 'physics_deadline_miss_percent',
                  'graph_cpu_percent', 'recorder_msgs_per_s', 'mcap_writer_alone_msgs_per_s',
                  'replay_timing_error_p50_ms', 'replay_timing_error_p99_ms')
_TARGET = re.compile(r'^\s*(p\d+\s*)?(<=|>=|<|>)\s*([-+0-9.eE]+)\s*$')

CSS = """
body { font-family: sans-serif; max-width: 1100px; margin: 2em auto; color: #222;
       line-height: 1.4; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: .9em; }
th, td { border: 1px solid #ccc; padding: .25em .5em; text-align: left; vertical-align: top; }
th { background: #f3f3f3; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
.pass { color: #0a6b0a; font-weight: bold; } .fail { color: #b00020; font-weight: bold; }
.na { color: #777; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: .9em; color: #555; }
.note { font-size: .85em; color: #555; }
"""


def _e(text) -> str:
    return html.escape(str(text), quote=True)


def format_value(value: float) -> str:
    """Format a number as the tables show it (4 significant digits; nan as 'none')."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return 'none'
    if isinstance(value, float) and math.isinf(value):
        return 'inf' if value > 0 else '-inf'
    if isinstance(value, (int,)) or float(value).is_integer() and abs(value) < 1e6:
        return f'{value:g}'
    return f'{value:.4g}'


def not_measured(entry: Mapping) -> bool:
    """Whether a benchmark figure could not be measured (value null / NaN, or marked so)."""
    value = entry.get('value')
    return bool(entry.get('not_measured')) or value is None or (
        isinstance(value, float) and math.isnan(value))


def target_met(value, target: str) -> Optional[bool]:
    """Whether ``value`` meets a target written like '< 2', '>= 10', 'p99 < 2' (else None).

    A figure that was not measured (``None`` or NaN) fails every comparison target: the old
    convention of a stand-in -1 made ``-1 < 0.1`` pass.
    """
    match = _TARGET.match(target or '')
    if not match or match.group(1):
        return None
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return False
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    limit = float(match.group(3))
    op = match.group(2)
    return {'<': value < limit, '<=': value <= limit, '>': value > limit,
            '>=': value >= limit}[op]


def _verdict(passed: Optional[bool]) -> str:
    if passed is None:
        return '<span class="na">-</span>'
    return '<span class="pass">pass</span>' if passed else '<span class="fail">fail</span>'


def checks_table(checks: Iterable[Check], with_experiment: bool = True) -> str:
    head = (('experiment',) if with_experiment else ()) + (
        'quantity', 'paper / reference', 'simulated', 'tolerance', 'verdict', 'kind')
    rows = ['<table><tr>' + ''.join(f'<th>{h}</th>' for h in head) + '</tr>']
    for c in checks:
        unit = '' if c.unit in ('-', '', 'bool') else f' {c.unit}'
        shown = ('yes' if c.value else 'no') if c.unit == 'bool' else format_value(c.value)
        reference = _e(c.reference) + ('' if c.source == 'paper'
                                       else f' <span class="note">({_e(c.source)})</span>')
        verdict = _verdict(c.passed)
        if c.deviation and not c.passed:
            verdict += f'<br><span class="note">known deviation: {_e(c.deviation)}</span>'
        cells = ([f'<td>{_e(c.experiment)}</td>'] if with_experiment else []) + [
            f'<td>{_e(c.quantity)}</td>', f'<td>{reference}</td>',
            f'<td class="num">{_e(shown)}{_e(unit)}</td>',
            f'<td>{_e(c.tolerance)}</td>', f'<td>{verdict}</td>',
            f'<td class="role-{_e(c.role)}">{_e(ROLES[c.role])}</td>']
        rows.append('<tr>' + ''.join(cells) + '</tr>')
    rows.append('</table>')
    return '\n'.join(rows)


def role_summary(checks: Sequence[Check]) -> str:
    """Say which passes are earned: passes by kind (fitted target, configured, prediction)."""
    counts = {role: [0, 0] for role in ROLES}
    for c in checks:
        counts[c.role][0] += bool(c.passed)
        counts[c.role][1] += 1
    parts = ['%d of %d %ss' % (p, n, ROLES[role]) for role, (p, n) in counts.items() if n]
    return ('Passes by kind: ' + ', '.join(parts) + '. A fitted target passes because '
            '<code>ampsphere calibrate</code> fitted the model to it, a configured value '
            'because a parameter sets it; only a prediction is evidence of the model '
            '(docs/identification.md).')


def bench_table(bench: Optional[Mapping[str, Mapping]]) -> str:
    if not bench:
        return ('<p class="note">No benchmark figures: run <code>make bench</code> (it writes '
                '<code>out/bench.json</code> and refreshes this table).</p>')
    names = [n for n in BENCH_HEADLINE if n in bench] + sorted(
        n for n in bench if n not in BENCH_HEADLINE)
    rows = ['<table><tr><th>figure</th><th>value</th><th>target</th><th>met</th></tr>']
    for name in names:
        entry = bench[name]
        if not isinstance(entry, Mapping) or 'value' not in entry:
            continue
        value = entry['value']
        unit = entry.get('unit', '')
        target = str(entry.get('target', ''))
        if not_measured(entry):
            why = entry.get('not_measured')
            text, unit = 'not measured', (f'({why})' if isinstance(why, str) else '')
            verdict = target_met(None, target)
            verdict = False if verdict is None else verdict  # never a pass
        else:
            text = format_value(value) if isinstance(value, (int, float)) else str(value)
            verdict = target_met(value, target)
        rows.append(f'<tr><td>{_e(name)}</td><td class="num">{_e(text)} {_e(unit)}</td>'
                    f'<td>{_e(target)}</td><td>{_verdict(verdict)}</td></tr>')
    rows.append('</table>')
    return '\n'.join(rows)


def _figure_html(caption: str, png: bytes) -> str:
    data = base64.b64encode(png).decode('ascii')
    return (f'<figure><img alt="{_e(caption)}" src="data:image/png;base64,{data}">'
            f'<figcaption>{_e(caption)}</figcaption></figure>')


def _anchor(label: str) -> str:
    return re.sub(r'[^a-z0-9]+', '-', label.lower()).strip('-')


def render(sections: Sequence[Section], *, bench: Optional[Mapping] = None,
           failed: Sequence[tuple] = (), meta: Optional[Mapping[str, str]] = None) -> str:
    """Return the report page as a string.

    :param failed: ``(label, reason)`` of the experiments that could not run or be analysed.
    """
    beyond = [s for s in sections if s.group == 'beyond']
    sections = [s for s in sections if s.group != 'beyond']
    checks: List[Check] = [c for s in sections for c in s.checks]
    passed = sum(c.passed for c in checks)
    deviations = sum((not c.passed) and bool(c.deviation) for c in checks)
    parts = ['<!DOCTYPE html>', '<html lang="en"><head><meta charset="utf-8">',
             "<title>ampsphere: the paper's experiments reproduced</title>",
             f'<style>{CSS}</style></head><body>',
             "<h1>ampsphere: the paper's experiments, reproduced in simulation</h1>",
             '<p>The amphibious spherical robot (a 350 mm acrylic shell rolled by a ballast '
             'pendulum and yawed by a spinning rotator, with 16 fins for swimming), simulated '
             "by the ampsphere ROS 2 graph: the pilot's transmitter, the receiver and its ESCs, "
             'the dynamics node and the PID loops, every run recorded to an MCAP bag and '
             'analysed from it. Figures and table numbers refer to the paper.</p>']
    if meta:
        parts.append('<p class="note">' + '; '.join(f'{_e(k)}: {_e(v)}' for k, v in meta.items())
                     + '</p>')
    parts.append('<h2 id="verdicts">Paper against simulation</h2>')
    parts.append(f'<p>{passed} of {len(checks)} checks pass'
                 + (f'; {deviations} of the failures are known deviations of the model, '
                    'explained in docs/model.md' if deviations else '') + '.</p>')
    parts.append('<p class="note">' + role_summary(checks) + '</p>')
    if failed:
        parts.append('<p class="fail">Experiments that could not run: '
                     + '; '.join(f'{_e(label)} ({_e(reason)})' for label, reason in failed)
                     + '</p>')
    parts.append('<p>' + ' | '.join(f'<a href="#{_anchor(s.label)}">{_e(s.label)}</a>'
                                    for s in sections)
                 + (' | <a href="#beyond">Beyond the paper</a>' if beyond else '')
                 + ' | <a href="#bench">Benchmarks</a></p>')
    parts.append(checks_table(checks))
    for section in sections:
        parts += _section_html(section, 'h2')
    if beyond:
        beyond_checks = [c for s in beyond for c in s.checks]
        parts.append('<h2 id="beyond">Beyond the paper</h2>')
        parts.append('<p>The amphibious world the paper does not test: the headless model in '
                     'the shipped worlds (docs/world.md), from bags like the runs above. The '
                     "references are the project's targets and the physics the model must obey "
                     f'(each names its source): {sum(c.passed for c in beyond_checks)} of '
                     f'{len(beyond_checks)} hold.</p>')
        parts.append(checks_table(beyond_checks))
        for section in beyond:
            parts += _section_html(section, 'h3')
    parts.append('<h2 id="bench">Benchmarks</h2>')
    parts.append('<p>From <code>make bench</code> on this machine; each figure beside its '
                 'target (baselines measured in the same run are marked as such).</p>')
    parts.append(bench_table(bench))
    parts.append('</body></html>')
    return '\n'.join(parts) + '\n'


def _section_html(section: Section, heading: str) -> List[str]:
    parts = [f'<{heading} id="{_anchor(section.label)}">{_e(section.title)}</{heading}>',
             f'<p>{section.text}</p>']
    for caption, png in section.figures:
        parts.append(_figure_html(caption, png))
    parts.append(checks_table(section.checks, with_experiment=False))
    if section.bags:
        parts.append('<p class="note">Bags: ' + ', '.join(
            f'<code>{_e(b)}</code>' for b in section.bags) + '</p>')
    return parts


def report_json(sections: Sequence[Section], *, bench=None, failed=(), meta=None) -> str:
    """Return the report's numbers as JSON (checks with verdicts, metrics, bags)."""
    def clean(value):
        if isinstance(value, float) and not math.isfinite(value):
            return None if math.isnan(value) else ('inf' if value > 0 else '-inf')
        return value

    data = {
        'meta': dict(meta or {}),
        'failed': [{'experiment': label, 'reason': reason} for label, reason in failed],
        'sections': [{'label': s.label, 'title': s.title, 'group': s.group,
                      'bags': list(s.bags),
                      'metrics': {k: clean(v) for k, v in s.metrics.items()},
                      'checks': [{k: clean(v) for k, v in c.as_dict().items()}
                                 for c in s.checks]} for s in sections],
        'bench': dict(bench or {}),
    }
    return json.dumps(data, indent=2, sort_keys=False) + '\n'
