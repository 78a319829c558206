"""The sweep's table: one row per design point, as CSV and, where pyarrow is installed, Parquet."""

from __future__ import annotations

import csv
from pathlib import Path


def columns(rows: list[dict]) -> list[str]:
    """Column names in order: those of the first row (inputs first, then measures)."""
    return list(rows[0])


def write_csv(rows: list[dict], path: Path) -> Path:
    """Rows as CSV, numbers in full (repr) precision."""
    with open(path, 'w', encoding='utf-8', newline='') as stream:
        writer = csv.DictWriter(stream, fieldnames=columns(rows))
        writer.writeheader()
        writer.writerows(rows)
    return path


def write_parquet(rows: list[dict], path: Path) -> Path | None:
    """Rows as Parquet; None (nothing written) when pyarrow is not installed."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    names = columns(rows)
    pq.write_table(pa.table({name: [row[name] for row in rows] for name in names}), path)
    return path
