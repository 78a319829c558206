"""The sweep's HTML index: what was varied, the fastest points, the pictures, the tables."""

from __future__ import annotations

import html
from pathlib import Path

from ..html_page import CSS, Plot, figure, table
from .measure import MEASURES

TOP_ROWS = 10  # fastest points listed


def cell(value) -> str:
    """A table cell: text as is, numbers to 4 significant digits."""
    return value if isinstance(value, str) else f'{value:.4g}'


def write_page(
    out: Path,
    title: str,
    summary: list[str],
    rows: list[dict],
    inputs: list[str],
    plots: list[Plot],
    files: list[Path],
) -> Path:
    """Write out/index.html; returns its path."""
    measures = [c for c in rows[0] if c in MEASURES]
    fastest = sorted(rows, key=lambda r: -r['speed_m_s'])[:TOP_ROWS]
    header = inputs + [f'{MEASURES[c][1]} ({MEASURES[c][0]})' for c in measures]
    parts = [
        f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        f'<title>{html.escape(title)}</title><style>{CSS}</style></head><body>',
        f'<h1>{html.escape(title)}</h1>',
        '<h2>Summary</h2><ul class="summary">',
        *[f'<li>{html.escape(line)}</li>' for line in summary],
        '</ul>',
        '<p class="meta">Tables: '
        + ', '.join(f'<a href="{html.escape(p.name)}">{html.escape(p.name)}</a>' for p in files)
        + '</p>',
        f'<h2>The {len(fastest)} fastest points</h2>',
        table(
            header,
            [[cell(r[c]) for c in inputs + measures] for r in fastest],
            ['largest'] + [''] * (len(fastest) - 1),
        ),
        '<h2>Pictures</h2>',
        *[figure(p) for p in plots],
        '</body></html>',
    ]
    page = out / 'index.html'
    page.write_text('\n'.join(parts), encoding='utf-8')
    return page
