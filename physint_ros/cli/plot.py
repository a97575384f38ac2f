"""The force profile of one trial (000 Fig. 6 style), from an episode's series.

`series` is the `series` of a core.episode result: t (s since the request, the episode's
clock), phase (index in core.episode.PHASES), force_free (along the task direction, what
the cap limits), force_constrained (across it), torque (|torque| of the hand on the
object at H) and joint (travel of the success joint, rad or m). physint-run and
physint-bench draw the same figure from the same signal.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence


def plot_profile(series: Mapping[str, Sequence[float]], path: Path, title: str,
                 force_cap: float | None, overshoot: float,
                 phase_marks: Sequence[tuple[float, str]] = ()) -> None:
    """Forces against time, the torque and the joint travel below; matplotlib's Agg
    backend, written to `path`."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True,
                             gridspec_kw={'height_ratios': [3, 2, 1.4]})
    ax_f, ax_m, ax_q = axes
    t = np.asarray(series.get('t', ()), dtype=float)
    if t.size:
        ax_f.plot(t, series['force_free'], color='tab:blue',
                  label='force along the task direction (free axis)')
        ax_f.plot(t, series['force_constrained'], color='tab:gray', lw=0.8,
                  label='|force| across it (constrained axes)')
        ax_m.plot(t, series['torque'], color='tab:red', lw=0.9, label='|torque| at H')
        ax_q.plot(t, series['joint'], color='k', lw=1)
    if force_cap:
        ax_f.axhline(force_cap, color='tab:orange', ls='--', lw=1, label=f'cap {force_cap:g} N')
        ax_f.axhline(force_cap * (1 + overshoot), color='tab:red', ls=':', lw=1,
                     label=f'cap + {overshoot:.0%}')
    for ax in axes:
        for t_mark, _ in phase_marks:
            ax.axvline(t_mark, color='0.75', lw=0.8)
    for t_mark, name in phase_marks:
        ax_f.annotate(name, (t_mark, 1.0), xycoords=('data', 'axes fraction'), fontsize=7,
                      rotation=90, va='top', ha='right', color='0.4')
    ax_f.set_ylabel('force (N)')
    ax_m.set_ylabel('torque (N·m)')
    ax_q.set_ylabel('joint travel\n(rad or m)')
    ax_q.set_xlabel('time since the request (s, the graph\'s clock)')
    for ax in (ax_f, ax_m):
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc='upper left', fontsize=8)
    ax_f.set_title(title)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
