"""Writing a sweep's table: CSV (floats by ``repr``, empty where NaN) or Parquet (pyarrow),
atomically and byte for byte the same for the same table."""

from __future__ import annotations

import csv
import io
from collections.abc import Collection, Mapping
from pathlib import Path

import numpy as np

from linkc.errors import ArgumentError

FORMATS = (".csv", ".parquet")


def table_format(path: str) -> str:
    """``"csv"`` or ``"parquet"`` from the suffix of ``path`` (``-``: CSV on stdout)."""
    if path == "-":
        return "csv"
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise ArgumentError(f"`output` {path!r}: the table must end in .csv or .parquet")
    if suffix == ".parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ArgumentError("`output`: Parquet needs pyarrow (pip install "
                                "'linkc[parquet]'); or write .csv") from None
    return suffix[1:]


def _cell(v: float, integer: bool) -> str:
    if not np.isfinite(v):
        return ""
    if integer:
        return str(int(v))
    v = float(v)
    return repr(0.0 if v == 0.0 else v)


def csv_text(table: Mapping[str, np.ndarray], integers: Collection[str] = ()) -> str:
    """The table as CSV: a header row, then one row per design."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    names = list(table)
    writer.writerow(names)
    cols = [np.asarray(table[n], dtype=float) for n in names]
    flags = [n in integers for n in names]
    rows = len(cols[0]) if cols else 0
    for r in range(rows):
        writer.writerow([_cell(c[r], f) for c, f in zip(cols, flags, strict=True)])
    return buf.getvalue()


def parquet_bytes(table: Mapping[str, np.ndarray], integers: Collection[str] = ()) -> bytes:
    """The table as Parquet: float64 columns, int64 (nullable) for flags and counts."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrays = []
    for name, col in table.items():
        col = np.asarray(col, dtype=float)
        missing = ~np.isfinite(col)
        if name in integers:
            arrays.append(pa.array(np.where(missing, 0, col).astype(np.int64),
                                   type=pa.int64(), mask=missing))
        else:
            arrays.append(pa.array(col, type=pa.float64(), mask=np.isnan(col)))
    buf = io.BytesIO()
    pq.write_table(pa.table(arrays, names=list(table)), buf)
    return buf.getvalue()


def write_table(path: str, table: Mapping[str, np.ndarray], integers: Collection[str] = ()
                ) -> None:
    """Write ``table`` to ``path`` (.csv or .parquet, ``-``: CSV on stdout) atomically."""
    import sys

    from linkc.export.atomic import write_bytes_atomic, write_text_atomic

    fmt = table_format(path)
    if fmt == "parquet":
        write_bytes_atomic(path, parquet_bytes(table, integers))
    elif path == "-":
        sys.stdout.write(csv_text(table, integers))
    else:
        write_text_atomic(path, csv_text(table, integers))
