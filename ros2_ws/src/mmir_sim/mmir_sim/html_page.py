"""The pieces of the HTML pages the tools write (report, sweep): style, tables, figures."""

from __future__ import annotations

import html
from dataclasses import dataclass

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


@dataclass
class Plot:
    """One PNG of a page and what it shows."""

    file: str
    title: str
    caption: str


def table(header: list[str], rows: list[list[str]], classes: list[str] | None = None) -> str:
    """An HTML table of text cells; classes: a CSS class per row (or '')."""
    head = ''.join(f'<th>{html.escape(h)}</th>' for h in header)
    body = []
    for number, row in enumerate(rows):
        css = f' class="{classes[number]}"' if classes and classes[number] else ''
        body.append(f'<tr{css}>' + ''.join(f'<td>{html.escape(c)}</td>' for c in row) + '</tr>')
    return f'<table><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table>'


def figure(plot: Plot) -> str:
    """A PNG with its title and caption."""
    return (
        f'<figure><img src="{plot.file}" alt="{html.escape(plot.title)}">'
        f'<figcaption><strong>{html.escape(plot.title)}.</strong> '
        f'{html.escape(plot.caption)}</figcaption></figure>'
    )
