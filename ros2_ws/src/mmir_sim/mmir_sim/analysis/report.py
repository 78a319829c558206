"""The report of a diagnosis: PNG plots and one HTML page (mmir-model report).

write_report(diagnosis, out_dir) draws, for the diagnosed run, the base
model and the final model of the error ladder (the base model with every
selected effect), each replayed over the whole run from its first gait
cycle (see compare):

* displacement.png: measured and model forward displacement and velocity of
  both modules over the first seconds (as the paper's Figs. 6-8);
* displacement_run.png: the same displacement over the whole run;
* residual.png: measured minus model position of each module, in its own
  frame, over time, shaded by the final model's stroke;
* phase.png: the residual folded over the crank angle, per module and
  direction, before and after the selected effects;
* trajectory.png: the electronics module's path in the plane (as Fig. 9);
* ladder.png and ranking.png: held-out error per ladder step and per
  candidate, with the tracking-noise floor.

index.html shows them with the diagnosis' own sentences and tables; every
number on it is taken from the diagnosis or computed from its run and
effects. Plots are drawn on matplotlib Figures directly (Agg), so no display
or pyplot state is involved.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from scipy.signal import savgol_filter

from .compare import Comparison, compare
from .localize import DIRECTIONS, MODULES, STROKES, Localization, StrokeResidual

ZOOM_S = 2.0                # length of the zoomed displacement window (s), as Figs. 6-8
RESIDUAL_ZOOM_S = 1.0       # length of the zoomed residual window (s)
VELOCITY_WINDOW_S = 0.055   # Savitzky-Golay window for the measured velocity (s)
DPI = 110
MODULE_COLOURS = ('tab:blue', 'tab:orange')
MODEL_STYLES = {'measured': '-', 'base': '--', 'final': ':'}
CONTRACTION_SHADE = '#e8e8f4'
LOG_SCALE_RATIO = 10.0      # bar charts switch to a log axis when values span this much


@dataclass
class Plot:
    """One PNG of the report and what it shows."""

    file: str
    title: str
    caption: str


def _model_label(effects) -> str:
    return 'base + ' + ' + '.join(e.name for e in effects) if effects else 'base model'


def _travelled(poses: np.ndarray) -> np.ndarray:
    """(n, 2) distance (m) each module has moved along the robot's own heading since row 0.

    The heading is the line from the motor to the electronics module, so a
    turning run still reads as forward progress, as in the paper's straight
    runs (Figs. 6-8). Rows before a finite pose stay NaN.
    """
    heading = np.arctan2(poses[:, 1] - poses[:, 4], poses[:, 0] - poses[:, 3])
    out = np.full((poses.shape[0], 2), np.nan)
    finite = np.flatnonzero(np.isfinite(heading))
    h = heading[finite[:-1]]
    for k in range(2):
        x, y = poses[finite, 3 * k], poses[finite, 3 * k + 1]
        step = np.cos(h) * np.diff(x) + np.sin(h) * np.diff(y)
        out[finite, k] = np.concatenate([[0.0], np.cumsum(step)])
    return out


def _displacements(comparison: Comparison) -> dict:
    """Forward displacement (m) of each module, measured and model, (n, 2) each.

    The model's curves start from the measured value where its replay starts.
    """
    measured = _travelled(comparison.run.trajectory.poses())
    model = _travelled(comparison.replay.poses)
    first = int(np.flatnonzero(np.isfinite(model[:, 0]))[0])
    return {'measured': measured, 'model': model + measured[first]}


def _frame_residuals(comparison: Comparison) -> np.ndarray:
    """(n, 2 modules, 2) longitudinal and transverse residual (m) in each model module's frame."""
    residual = comparison.replay.position_residuals(comparison.run)
    out = np.empty((residual.shape[0], 2, 2))
    for k in range(2):
        heading = comparison.replay.poses[:, 3 * k + 2]
        dx, dy = residual[:, 2 * k], residual[:, 2 * k + 1]
        out[:, k, 0] = np.cos(heading) * dx + np.sin(heading) * dy
        out[:, k, 1] = -np.sin(heading) * dx + np.cos(heading) * dy
    return out


def _shade_contraction(ax, t: np.ndarray, crank_angle: np.ndarray) -> None:
    """Shade the samples where the crank is in its contraction half (0 to pi)."""
    contraction = np.isfinite(crank_angle) & (np.mod(crank_angle, 2.0 * np.pi) < np.pi)
    ax.fill_between(t, 0.0, 1.0, where=contraction, color=CONTRACTION_SHADE, linewidth=0,
                    transform=ax.get_xaxis_transform(), label='contraction stroke')


def _save(fig: Figure, path: Path) -> None:
    fig.savefig(path, dpi=DPI)


def _plot_displacement_zoom(path: Path, models: dict, t: np.ndarray, start: float) -> None:
    fig = Figure(figsize=(10, 7), layout='constrained')
    ax_x, ax_v = fig.subplots(2, 1, sharex=True)
    window = (t >= start) & (t <= start + ZOOM_S)
    dt = float(np.median(np.diff(t)))
    width = max(5, round(VELOCITY_WINDOW_S / dt) | 1)
    first = next(iter(models.values()))
    for k, module in enumerate(MODULES):
        colour = MODULE_COLOURS[k]
        measured = first['displacement']['measured'][:, k]
        ax_x.plot(t[window], 1000 * measured[window], MODEL_STYLES['measured'], color=colour,
                  lw=1.0, label=f'{module}: measured')
        velocity = savgol_filter(measured, width, 2, deriv=1, delta=dt)
        ax_v.plot(t[window], 1000 * velocity[window], MODEL_STYLES['measured'], color=colour,
                  lw=1.0, label=f'{module}: measured')
        for key, model in models.items():
            displacement = model['displacement']['model'][:, k]
            ax_x.plot(t[window], 1000 * displacement[window], MODEL_STYLES[key], color=colour,
                      lw=1.6, label=f'{module}: {model["label"]}')
            ax_v.plot(t[window], 1000 * np.gradient(displacement, dt)[window],
                      MODEL_STYLES[key], color=colour, lw=1.6)
    ax_x.set_ylabel('forward displacement (mm)')
    ax_v.set_ylabel('forward velocity (mm/s)')
    ax_v.set_xlabel('time (s)')
    ax_x.set_title(f'Measured vs model, first {ZOOM_S:g} s from the first gait cycle')
    ax_x.legend(fontsize=8, ncol=2, loc='upper left')
    for ax in (ax_x, ax_v):
        ax.grid(alpha=0.3)
    _save(fig, path)


def _plot_displacement_run(path: Path, models: dict, t: np.ndarray) -> None:
    fig = Figure(figsize=(10, 4.5), layout='constrained')
    ax = fig.subplots()
    first = next(iter(models.values()))
    for k, module in enumerate(MODULES):
        colour = MODULE_COLOURS[k]
        ax.plot(t, 1000 * first['displacement']['measured'][:, k], MODEL_STYLES['measured'],
                color=colour, lw=1.0, label=f'{module}: measured')
        for key, model in models.items():
            ax.plot(t, 1000 * model['displacement']['model'][:, k], MODEL_STYLES[key],
                    color=colour, lw=1.6, label=f'{module}: {model["label"]}')
    ax.set_xlabel('time (s)')
    ax.set_ylabel('forward displacement (mm)')
    ax.set_title('Measured vs model over the whole run')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    _save(fig, path)


def _plot_residual(path: Path, models: dict, t: np.ndarray, shade_model: str) -> None:
    fig = Figure(figsize=(11, 6.5), layout='constrained')
    axes = fig.subplots(2, 2, sharex='col', width_ratios=(2.2, 1))
    crank = models[shade_model]['comparison'].replay.crank_angle
    covered = np.isfinite(crank)
    middle = 0.5 * (t[covered][0] + t[covered][-1])
    zoom = (t >= middle - 0.5 * RESIDUAL_ZOOM_S) & (t <= middle + 0.5 * RESIDUAL_ZOOM_S)
    colours = {'base': 'tab:red', 'final': 'tab:green'}
    for k, module in enumerate(MODULES):
        for column, mask in enumerate((covered, zoom)):
            ax = axes[k, column]
            _shade_contraction(ax, t[mask], crank[mask])
            for key, model in models.items():
                residual = model['residual']
                for d, style in ((0, '-'), (1, '--')):
                    ax.plot(t[mask], 1000 * residual[mask, k, d], style, color=colours[key],
                            lw=1.0, label=f'{model["label"]}, {DIRECTIONS[d]}')
            ax.axhline(0.0, color='k', lw=0.5)
            ax.grid(alpha=0.3)
            if column == 0:
                ax.set_ylabel(f'{module} module\nmeasured - model (mm)')
        axes[k, 1].set_title(f'{module}: {RESIDUAL_ZOOM_S:g} s in the middle', fontsize=9)
    axes[0, 0].set_title('Position residual in each module\'s frame; shaded: contraction '
                         f'stroke of the {models[shade_model]["label"]}', fontsize=10)
    axes[0, 0].legend(fontsize=8, loc='upper left')
    for ax in axes[1]:
        ax.set_xlabel('time (s)')
    _save(fig, path)


def _plot_phase(path: Path, before: Localization, after: Localization, labels: tuple) -> None:
    fig = Figure(figsize=(11, 6), layout='constrained')
    axes = fig.subplots(2, 3, sharex=True)
    phase_deg = np.degrees(before.phase_bins_rad)
    for k, module in enumerate(MODULES):
        for d, direction in enumerate(DIRECTIONS):
            ax = axes[k, d]
            ax.axvspan(0.0, 180.0, color=CONTRACTION_SHADE, lw=0)
            scale, unit = (math.degrees(1.0), 'deg') if direction == 'yaw' else (1000.0, 'mm')
            ax.plot(phase_deg, scale * before.phase_residual[module][direction], '-o',
                    ms=3, color='tab:red', label=labels[0])
            if after is not None:
                ax.plot(phase_deg, scale * after.phase_residual[module][direction], '-o',
                        ms=3, color='tab:green', label=labels[1])
            ax.axhline(0.0, color='k', lw=0.5)
            ax.set_title(f'{module}, {direction}', fontsize=9)
            ax.set_ylabel(f'residual ({unit})')
            ax.grid(alpha=0.3)
            ax.set_xticks(range(0, 361, 90))
    for ax in axes[1]:
        ax.set_xlabel('crank angle (deg)')
    axes[0, 0].legend(fontsize=8)
    fig.suptitle('Residual since the start of the cycle, folded over the crank angle (mean '
                 'over cycles); 0 deg = full extension, shaded: contraction stroke', fontsize=10)
    _save(fig, path)


def _plot_trajectory(path: Path, models: dict, run) -> None:
    fig = Figure(figsize=(7.5, 6.5), layout='constrained')
    ax = fig.subplots()
    traj = run.trajectory
    ax.plot(1000 * traj.x1, 1000 * traj.y1, '-', color='k', lw=0.8, label='measured')
    colours = {'base': 'tab:red', 'final': 'tab:green'}
    for key, model in models.items():
        poses = model['comparison'].replay.poses
        ax.plot(1000 * poses[:, 0], 1000 * poses[:, 1], MODEL_STYLES[key], color=colours[key],
                lw=1.8, label=model['label'])
    ax.plot(1000 * traj.x1[0], 1000 * traj.y1[0], 'ko', ms=5, label='start')
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('x (mm)')
    ax.set_ylabel('y (mm)')
    ax.set_title('Electronics module centre in the plane')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, path)


def _plot_ladder(path: Path, diagnosis) -> None:
    fig = Figure(figsize=(7.5, 4.5), layout='constrained')
    ax = fig.subplots()
    labels = ['base'] + ['+ ' + s.effects[-1].name for s in diagnosis.ladder[1:]]
    heldout = [1000 * s.heldout_rmse_m for s in diagnosis.ladder]
    fitted = [1000 * s.fit_rmse_m for s in diagnosis.ladder]
    x = np.arange(len(labels))
    bars = ax.bar(x - 0.2, heldout, 0.4, color='tab:blue', label='held-out RMSE')
    ax.bar(x + 0.2, fitted, 0.4, color='tab:gray', label='fitted windows RMSE')
    ax.bar_label(bars, fmt='%.2f', fontsize=8)
    ax.axhline(1000 * diagnosis.noise_floor_m, color='k', ls='--', lw=1,
               label=f'tracking-noise floor {1000 * diagnosis.noise_floor_m:.2f} mm')
    if max(heldout + fitted) > LOG_SCALE_RATIO * min(heldout + fitted):
        ax.set_yscale('log')
    ax.set_xticks(x, labels)
    ax.set_ylabel('position RMSE (mm)')
    ax.set_title('Error ladder')
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis='y')
    _save(fig, path)


def _plot_ranking(path: Path, diagnosis) -> None:
    fig = Figure(figsize=(7.5, 0.5 * len(diagnosis.ranking) + 1.5), layout='constrained')
    ax = fig.subplots()
    names = [c.effect for c in diagnosis.ranking][::-1]
    values = [1000 * c.score.heldout_rmse_m for c in diagnosis.ranking][::-1]
    colours = ['tab:green' if c.accepted else 'tab:gray' for c in diagnosis.ranking][::-1]
    bars = ax.barh(names, values, color=colours)
    ax.bar_label(bars, fmt='%.2f', fontsize=8)
    ax.axvline(1000 * diagnosis.baseline.heldout_rmse_m, color='tab:red', lw=1,
               label='base model')
    ax.axvline(1000 * diagnosis.noise_floor_m, color='k', ls='--', lw=1,
               label='tracking-noise floor')
    if max(values) > LOG_SCALE_RATIO * min(values):
        ax.set_xscale('log')
    ax.set_xlabel('held-out position RMSE (mm); green: accepted')
    ax.set_title('Candidates, each fitted alone on top of the base model')
    fig.legend(fontsize=8, loc='outside lower center', ncol=2)
    ax.grid(alpha=0.3, axis='x')
    _save(fig, path)


def _mm(value_m: float) -> str:
    return f'{value_m * 1000:.2f}'


def _params_text(values: dict) -> str:
    return ', '.join(f'{k}={v:.4g}' for k, v in values.items())


def _table(header: list[str], rows: list[list[str]], classes: list[str] | None = None) -> str:
    head = ''.join(f'<th>{html.escape(h)}</th>' for h in header)
    body = []
    for number, row in enumerate(rows):
        css = f' class="{classes[number]}"' if classes and classes[number] else ''
        body.append(f'<tr{css}>' + ''.join(f'<td>{html.escape(c)}</td>' for c in row) + '</tr>')
    return f'<table><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table>'


def _stroke_value(s: StrokeResidual) -> tuple[str, str]:
    if s.direction == 'yaw':
        return f'{math.degrees(s.mean):+.3f}', f'{math.degrees(s.standard_error):.3f}'
    return f'{s.mean * 1000:+.3f}', f'{s.standard_error * 1000:.3f}'


def _stroke_table(before: Localization, after: Localization | None) -> str:
    after_by_key = {(s.stroke, s.module, s.direction): s for s in (after.strokes if after
                                                                   else [])}
    largest = before.largest() if before.strokes else None
    header = ['stroke', 'module', 'direction', 'unit per cycle', 'base: mean', 'base: SE',
              'base: significance', 'cycles']
    if after is not None:
        header += ['final: mean', 'final: SE', 'final: significance']
    rows, classes = [], []
    for stroke in STROKES:
        for s in [s for s in before.strokes if s.stroke == stroke]:
            mean, error = _stroke_value(s)
            row = [s.stroke, s.module, s.direction, 'deg' if s.direction == 'yaw' else 'mm',
                   mean, error, f'{s.significance:.1f}', str(s.cycles)]
            other = after_by_key.get((s.stroke, s.module, s.direction))
            if after is not None:
                if other is None:
                    row += ['', '', '']
                else:
                    row += [*_stroke_value(other), f'{other.significance:.1f}']
            rows.append(row)
            classes.append('largest' if s is largest else '')
    return _table(header, rows, classes)


CSS = """
body { font-family: sans-serif; max-width: 1200px; margin: 1em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em;
     border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }
th { background: #f0f0f0; }
tr.accepted td { background: #e6f4e6; } tr.largest td { background: #fff4d6; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
.summary li { margin: 0.3em 0; }
.meta { color: #555; font-size: 0.9em; }
"""


def _page(diagnosis, models: dict, plots: list[Plot]) -> str:
    data = diagnosis.as_dict()
    run = diagnosis.run
    title = f'Model vs measurement: {Path(run.source).name}'
    parts = [f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
             f'<title>{html.escape(title)}</title><style>{CSS}</style></head><body>',
             f'<h1>{html.escape(title)}</h1>',
             f'<p class="meta">{html.escape(run.source)}: {html.escape(data["robot"])} on '
             f'{html.escape(data["surface"])}, {run.t[-1] - run.t[0]:.1f} s, '
             f'{run.cycle_starts.size - 1} gait cycles, tracking noise '
             f'{run.noise_m * 1000:.2f} mm; diagnosis: {data["model_runs"]} model runs in '
             f'{data["seconds"]:.1f} s</p>',
             '<h2>Summary</h2><ul class="summary">']
    parts += [f'<li>{html.escape(line)}</li>' for line in data['summary']]
    parts.append('</ul>')
    selected = data['selected']
    parts.append('<p><strong>Selected effects:</strong> '
                 + (html.escape(', '.join(f'{name} ({_params_text(data["selected_params"][name])})'
                                          for name in selected)) if selected else 'none')
                 + f'. Unexplained share of the model error above noise: '
                   f'{data["unexplained_fraction"]:.0%}.</p>')
    by_file = {p.file: p for p in plots}

    def figure(name):
        plot = by_file[name]
        return (f'<figure><img src="{plot.file}" alt="{html.escape(plot.title)}">'
                f'<figcaption><strong>{html.escape(plot.title)}.</strong> '
                f'{html.escape(plot.caption)}</figcaption></figure>')

    parts.append('<h2>Error ladder</h2>')
    parts.append(_table(
        ['step', 'effects', 'parameters', 'held-out RMSE (mm)', 'fitted windows RMSE (mm)'],
        [[str(n), ' + '.join(step['effects']) or 'base model',
          '; '.join(f'{e}: {_params_text(p)}' for e, p in step['params'].items()),
          _mm(step['heldout_rmse_position_m']), _mm(step['fit_rmse_position_m'])]
         for n, step in enumerate(data['ladder'])]))
    parts.append(f'<p>Tracking-noise floor: {_mm(data["baseline"]["noise_floor_m"])} mm. '
                 f'Whole-run position RMSE of the base model: '
                 f'{_mm(data["baseline"]["rmse_position_m"])} mm.</p>')
    parts.append(figure('ladder.png'))
    parts.append('<h2>Candidates</h2>')
    parts.append(_table(
        ['rank', 'effect', 'fitted parameters', 'held-out RMSE (mm)', 'fitted windows RMSE (mm)',
         'delta BIC', 'accepted', 'model runs'],
        [[str(n), c['effect'], _params_text(c['params']), _mm(c['heldout_rmse_position_m']),
          _mm(c['fit_rmse_position_m']), f'{c["delta_bic"]:+.0f}',
          'yes' if c['accepted'] else 'no', str(c['model_runs'])]
         for n, c in enumerate(data['ranking'], start=1)],
        ['accepted' if c['accepted'] else '' for c in data['ranking']]))
    parts.append(figure('ranking.png'))
    parts.append('<h2>Whole-run comparison</h2><ul>')
    for model in models.values():
        parts.append(f'<li><strong>{html.escape(model["label"])}</strong><pre>'
                     + html.escape('\n'.join(model['comparison'].summary_lines()))
                     + '</pre></li>')
    parts.append('</ul>')
    parts.append(figure('displacement.png'))
    parts.append(figure('displacement_run.png'))
    parts.append(figure('trajectory.png'))
    parts.append('<h2>Where the model fails</h2>')
    parts.append(f'<p>Base model: {html.escape(data["localization"]["before"])}.</p>')
    if selected:
        parts.append(f'<p>With the selected effects: '
                     f'{html.escape(data["localization"]["after"])}.</p>')
    parts.append('<p>Residual per gait cycle over each stroke (measured minus model, each '
                 'cycle replayed on its own from its measured start; longitudinal forward, '
                 'transverse and yaw to the left positive). Highlighted: the largest.</p>')
    parts.append(_stroke_table(diagnosis.localization_before,
                               diagnosis.localization_after if selected else None))
    parts.append(figure('residual.png'))
    parts.append(figure('phase.png'))
    parts.append('</body></html>')
    return '\n'.join(parts)


def write_report(diagnosis, out_dir) -> Path:
    """Write the plots and index.html of a diagnosis into out_dir; returns the page's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    run = diagnosis.run
    t = run.t
    models = {}
    for key, effects in (('base', []), ('final', diagnosis.selected)):
        if key == 'final' and not effects:
            continue
        comparison = compare(run, run.params, effects)
        models[key] = {'label': _model_label(effects), 'comparison': comparison,
                       'displacement': _displacements(comparison),
                       'residual': _frame_residuals(comparison)}
    shade = 'final' if 'final' in models else 'base'
    final_label = models[shade]['label']
    start = float(run.cycle_starts[0])
    plots = [
        Plot('displacement.png', f'Displacement and velocity, first {ZOOM_S:g} s',
             'Forward displacement of each module along the robot\'s own heading, and its '
             'velocity (measured: Savitzky-Golay derivative), measured against the base '
             f'model and the {final_label}, both replayed from the first gait cycle.'),
        Plot('displacement_run.png', 'Displacement over the whole run',
             'The same over the whole run: a small error per cycle accumulates.'),
        Plot('trajectory.png', 'Plane trajectory',
             'Path of the electronics module centre, measured and modelled.'),
        Plot('residual.png', 'Position residual over time',
             'Measured minus model position of each module in the model module\'s frame '
             '(solid longitudinal, dashed transverse), shaded where the '
             f'{final_label}\'s crank is in its contraction stroke; right: a zoom.'),
        Plot('phase.png', 'Phase-folded residual',
             'Each gait cycle replayed on its own; the residual since its start, averaged '
             'over cycles by crank angle, for the base model and with the selected effects.'),
        Plot('ladder.png', 'Error ladder',
             'Held-out position RMSE after each added effect (fitted on the first part of '
             'the run, scored on the rest), and on the fitted windows.'),
        Plot('ranking.png', 'Candidate ranking',
             'Held-out position RMSE of each candidate effect fitted alone.'),
    ]
    _plot_displacement_zoom(out / 'displacement.png', models, t, start)
    _plot_displacement_run(out / 'displacement_run.png', models, t)
    _plot_trajectory(out / 'trajectory.png', models, run)
    _plot_residual(out / 'residual.png', models, t, shade)
    _plot_phase(out / 'phase.png', diagnosis.localization_before,
                diagnosis.localization_after if 'final' in models else None,
                ('base model', final_label))
    _plot_ladder(out / 'ladder.png', diagnosis)
    _plot_ranking(out / 'ranking.png', diagnosis)
    page = out / 'index.html'
    page.write_text(_page(diagnosis, models, plots), encoding='utf-8')
    return page
