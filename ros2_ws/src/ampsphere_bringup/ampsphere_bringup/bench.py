"""``ampsphere bench``: run every benchmark script and merge their figures into out/bench.json.

Each ``benchmarks/bench_*.py`` in the project root is run in its own process and prints one
JSON object mapping a figure's name to ``{"value": number, "unit": str, "target": str}``.
Every benchmark measures its own baseline in the same run (these machines are shared and
noisy), so ratios stay meaningful. A figure a benchmark could not measure has ``"value":
null`` and ``"not_measured": "why"``: it is listed as not measured and fails its target
(never a stand-in number that might pass).
"""

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys


def project_root():
    return Path(os.environ.get('AMPSPHERE_ROOT', Path.cwd()))


def main(argv=None, prog='ampsphere bench'):
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.split('\n')[0])
    parser.add_argument('--out', default=None, help='output JSON (default: out/bench.json)')
    parser.add_argument('-k', dest='select', default='',
                        help='run only benchmarks whose file name contains this text')
    args = parser.parse_args(argv)
    root = project_root()
    scripts = sorted((root / 'benchmarks').glob('bench_*.py'))
    scripts = [s for s in scripts if args.select in s.name]
    if not scripts:
        sys.stderr.write(f'{prog}: no benchmark scripts found in {root / "benchmarks"}\n')
        return 1
    figures, failed = {}, []
    for script in scripts:
        sys.stderr.write(f'bench: {script.name} ...\n')
        proc = subprocess.run([sys.executable, str(script)], cwd=root,
                              stdout=subprocess.PIPE, text=True, check=False)
        try:
            result = json.loads(proc.stdout)
        except json.JSONDecodeError:
            result = None
        if proc.returncode != 0 or not isinstance(result, dict):
            failed.append(script.name)
            sys.stderr.write(f'bench: {script.name} failed (exit {proc.returncode})\n')
            continue
        figures.update(result)
    out = Path(args.out) if args.out else root / 'out' / 'bench.json'
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(figures, indent=2, sort_keys=True) + '\n')
    from .paper.report import not_measured, target_met

    width = max((len(k) for k in figures), default=10)
    missing = []
    for name, fig in sorted(figures.items()):
        target = fig.get('target', '-')
        if not_measured(fig):
            missing.append(name)
            why = fig.get('not_measured')
            print(f'{name:<{width}}  {"not measured":>12} {"":<8} target {target}: FAIL'
                  + (f' ({why})' if isinstance(why, str) else ''))
            continue
        met = target_met(fig.get('value'), str(target))
        verdict = '' if met is None else (': met' if met else ': FAIL')
        value = fig.get('value')
        shown = f'{value:>12.4g}' if isinstance(value, (int, float)) else f'{value!s:>12}'
        print(f'{name:<{width}}  {shown} {fig.get("unit", ""):<8} target {target}{verdict}')
    if missing:
        sys.stderr.write(f'bench: {len(missing)} figure(s) not measured: '
                         f'{", ".join(missing)}\n')
    print(f'wrote {out}')
    report_dir = root / 'out'
    if args.out is None and (report_dir / 'report.html').exists() \
            and (report_dir / 'bags').is_dir():
        # A report from `make demo` is there: refresh its benchmark table from the new figures.
        from .demo import report_main
        report_main([], prog='ampsphere report')
    return 1 if failed else 0
