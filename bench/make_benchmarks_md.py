"""Regenerate docs/benchmarks.md: physint-bench once per error-bound setting, then one page
with the tables, the figures and what produced them (command, trials, seed, date, machine,
git commit).

    .venv/bin/python bench/make_benchmarks_md.py [--out docs/benchmarks.md] \
        [--bounds 5:0.02 --bounds 10:0.04[:SENSOR_SETS]] [--note TEXT] -- PHYSINT-BENCH ARGS...

Everything after `--` goes to physint-bench unchanged (scenarios or --all, --trials,
--seed, --jobs, --sensor-sets, --transport, ...); this script adds the bounds, --json and
--plots. A separate script rather than a `physint-bench --markdown` option because the page
joins several bench runs (one per bound setting) and records the machine and the commit,
which a measuring tool has no business collecting; physint-bench's --json is the interface.
Figures and per-trial JSON go to <out without .md>/<bounds>/ (docs/benchmarks/5deg_2cm/).
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import os
from pathlib import Path
import platform
import shlex
import subprocess
import sys
import time
from typing import NamedTuple

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from physint_ros.cli.bench import format_paired, format_table  # noqa: E402


class Bound(NamedTuple):
    """One error-bound setting: max rotation (deg), max translation (m), and the sensor
    sets for it (physint-bench's --sensor-sets; None: those of the bench arguments)."""

    deg: float
    m: float
    sensors: str | None = None

    @property
    def tag(self) -> str:
        return f'{self.deg:g}deg_{100 * self.m:g}cm'

    @property
    def label(self) -> str:
        return f'±{self.deg:g}° / ±{100 * self.m:g} cm'


def parse_bounds(text: str) -> Bound:
    """`DEG:M[:SENSOR_SETS]` -> Bound (e.g. 10:0.04:ft_tactile)."""
    parts = text.split(':')
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        deg, m = float(parts[0]), float(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(f'bounds are DEG:M[:SENSOR_SETS] (e.g. 5:0.02 or '
                                         f'10:0.04:ft_tactile), got {text!r}')
    return Bound(deg, m, (parts[2] or None) if len(parts) == 3 else None)


def cpu_model() -> str:
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict:
    import mujoco
    import numpy
    return {'cpu': cpu_model(), 'cores': os.cpu_count(), 'os': platform.platform(),
            'python': platform.python_version(), 'mujoco': mujoco.__version__,
            'numpy': numpy.__version__}


def git_commit() -> str:
    """HEAD, marked when the tree has uncommitted changes (the page would not reproduce)."""
    def git(*args):
        return subprocess.run(['git', *args], cwd=REPO, capture_output=True, text=True,
                              check=True).stdout.strip()
    try:
        head = git('rev-parse', 'HEAD')
        dirty = git('status', '--porcelain', '--untracked-files=no')
    except (OSError, subprocess.CalledProcessError):
        return 'unknown (not a git checkout)'
    return head + (' + uncommitted changes' if dirty else '')


def run_bench(bench_args: list[str], bound: Bound, out_dir: Path) -> dict:
    """One physint-bench run; returns its JSON report plus the command and wall time.
    Exit 1 (a cell below --min-success) still makes a page; 2 is an error."""
    out_dir = out_dir.resolve()   # physint-bench runs in the repository
    out_dir.mkdir(parents=True, exist_ok=True)
    args = [*bench_args, *(['--sensor-sets', bound.sensors] if bound.sensors else []),
            '--max-rotation-deg', f'{bound.deg:g}', '--max-translation-m', f'{bound.m:g}',
            '--json', _shown(out_dir / 'trials.json'), '--plots', _shown(out_dir)]
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(
        [str(REPO)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p])}
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, '-m', 'physint_ros.cli.bench', *args], cwd=REPO,
                          env=env)
    if proc.returncode not in (0, 1):
        raise SystemExit(f'physint-bench exited {proc.returncode}: {shlex.join(args)}')
    report = json.loads((out_dir / 'trials.json').read_text())
    report.pop('trial_results')
    return {**report, 'command': 'physint-bench ' + shlex.join(args),
            'wall_min': (time.perf_counter() - t0) / 60}


def _shown(path: Path) -> str:
    """A path as the page shows it: relative to the repository when inside it."""
    path = Path(path).absolute()
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


def _python() -> str:
    return _shown(Path(sys.executable))


def _rel(path: str, page: Path) -> str:
    return os.path.relpath(Path(path).resolve(), page.resolve().parent)


def comparison_table(runs: list[tuple[Bound, dict]]) -> list[str]:
    """Success rate (Wilson 95 %) per scenario x sensor set, one column per bound setting."""
    head = ['scenario', 'sensors'] + [b.label for b, _ in runs]
    keys = list(dict.fromkeys((r['scenario'], r['sensor_set'])
                              for _, rep in runs for r in rep['table']))
    lines = ['| ' + ' | '.join(head) + ' |', '|---|---|' + '---:|' * len(runs)]
    for key in keys:
        cells = list(key)
        for _, rep in runs:
            row = next((r for r in rep['table'] if (r['scenario'], r['sensor_set']) == key),
                       None)
            cells.append('-' if row is None else
                         f'{row["successes"]}/{row["trials"]} ({100 * row["ci95"][0]:.0f}-'
                         f'{100 * row["ci95"][1]:.0f}%)')
        lines.append('| ' + ' | '.join(cells) + ' |')
    return lines


def run_section(bound: Bound, rep: dict, page: Path) -> list[str]:
    lines = [f'## {bound.label}', '',
             f'`{rep["command"]}` ({rep["trials"]} trials, {rep["wall_min"]:.1f} min wall '
             f'with {rep["jobs"]} job(s){", Ray" if rep.get("cluster") else ""})', '',
             format_table(rep['table'], markdown=True), '']
    if rep.get('paired'):
        lines += ['Paired by trial seed (the same pose error with either sensor set); '
                  'McNemar: exact two-sided test on the discordant pairs.', '',
                  format_paired(rep['paired'], markdown=True), '']
    failed = [r for r in rep['table'] if r['failures']]
    if failed:
        lines += ['Failure reasons:', '']
        lines += [f'- {r["scenario"]} / {r["sensor_set"]}: ' + ', '.join(
            f'{k} ×{v}' for k, v in r['failures'].items()) for r in failed]
        lines.append('')
    plots = rep.get('plots') or []
    for p in plots:
        name = Path(p).stem
        caption = 'success rate' if name == 'success_rates' else \
            name.removeprefix('force_') + ': force profile of trial 0'
        lines.append(f'![{caption}]({_rel(p, page)})')
    return lines + ['']


def render(runs: list[tuple[Bound, dict]], page: Path, argv: list[str],
           note: str | None, info: dict, commit: str) -> str:
    first = runs[0][1]
    lines = ['# Benchmarks', '']
    if note:
        lines += [f'> **{note}**', '']
    lines += [
        'Generated by `bench/make_benchmarks_md.py`; `make bench` regenerates this page '
        '(do not edit it by hand).', '',
        f'- command: `{shlex.join([_python(), "bench/make_benchmarks_md.py", *argv])}`',
        f'- trials: {first["trials_per_cell"]} per scenario x sensor set and bound setting, '
        f'transport `{first["transport"]}`, seed {first["seed"]}; trial i of a scenario has '
        'seed SeedSequence((seed, crc32(name), i)), every sensor set runs the same seeds, '
        'the runner draws the pose error within the bounds (rotation uniform in ±bound '
        'about a random axis, translation uniform in [0, bound] in a random direction)',
        f'- date: {dt.datetime.now(dt.timezone.utc):%Y-%m-%d %H:%M} UTC',
        f'- machine: {info["cpu"]}, {info["cores"]} cores, {info["os"]}, Python '
        f'{info["python"]}, MuJoCo {info["mujoco"]}, numpy {info["numpy"]}',
        f'- git commit: {commit}', '',
        'Columns: successes / trials; rate; 95 % Wilson score interval; median duration '
        '(simulated s, all trials); median and max over trials of the peak force along the '
        'task direction (free axis) and across it (constrained axes).', '',
        '## Success rate by bound setting', '', *comparison_table(runs), '']
    for bound, rep in runs:
        lines += run_section(bound, rep, page)
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    split = argv.index('--') if '--' in argv else len(argv)
    own, bench_args = argv[:split], argv[split + 1:]
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--out', type=Path, default=REPO / 'docs' / 'benchmarks.md')
    p.add_argument('--bounds', type=parse_bounds, action='append', default=None,
                   metavar='DEG:M[:SENSOR_SETS]',
                   help='error bounds, repeatable (default 5:0.02, 10:0.04); SENSOR_SETS '
                        'overrides --sensor-sets for that bound')
    p.add_argument('--note', default=None, help='a line quoted at the top (e.g. SMOKE RUN)')
    args = p.parse_args(own)
    bounds = args.bounds or [Bound(5.0, 0.02), Bound(10.0, 0.04)]
    figures = args.out.with_suffix('')
    commit = git_commit()     # before the runs: their own figures and trials.json are tracked
    runs = [(b, run_bench(bench_args, b, figures / b.tag)) for b in bounds]
    args.out.write_text(render(runs, args.out, argv, args.note, machine(), commit))
    print(f'wrote {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
