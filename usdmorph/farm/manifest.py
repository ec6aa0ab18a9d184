"""Batch manifests: the rows of pairs to morph, from JSON or CSV.

JSON: a list of objects; CSV: a header row and one row per pair. Both name the keys
``source``, ``target``, ``output`` and any option of ``usdmorph morph`` by its long name
without the leading dashes, dashes or underscores alike (``"frames": "1:24"``,
``"source_prim": "/A/Mesh"``, ``"udim_out": true``). A flag is set by true / 1 / yes and left
out by false / 0 / no or an empty cell. Relative paths are relative to the manifest's folder.

Every row is checked against the option table (``usdmorph/options.py``) before anything
runs: its keys, the morph command's parser, and every range and cross-option check that a
morph makes, so a typo or a ``"uv_blend": 1.5`` in row 12 stops the batch at once with the
row's number instead of failing it hours later.
"""

from __future__ import annotations

import csv
import json
import os

from ..errors import InputError, InputNotFoundError, UsageError, quote_path
from ..options import ROW_REQUIRED, MorphOptions, from_namespace, morph_parser, row_arguments
from .rows import Row

#: keys every row needs (kept for 0.4 scripts: ``options.ROW_REQUIRED``)
REQUIRED = ROW_REQUIRED


def read_manifest(path: str) -> list[Row]:
    """The manifest's rows, each checked against the option table; raises a UsdMorphError
    naming the file, the row and the fix."""
    if not os.path.isfile(path):
        raise InputNotFoundError(f"manifest {quote_path(path)} does not exist; check the path.")
    try:
        with open(path, encoding="utf-8-sig", newline="") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read manifest {quote_path(path)}: {exc}; save it as UTF-8 text.") from None
    if path.lower().endswith(".csv"):
        records = _csv_records(path, text)
    else:
        records = _json_records(path, text)
    if not records:
        raise InputError(f"manifest {quote_path(path)} lists no rows; add one pair per row.")
    base = os.path.dirname(os.path.abspath(path))
    rows = [_row(path, base, number, record) for number, record in enumerate(records, start=1)]
    outputs: dict[str, int] = {}
    for row in rows:
        other = outputs.setdefault(os.path.realpath(row.output), row.number)
        if other != row.number:
            raise UsageError(f"manifest {quote_path(path)} rows {other} and {row.number} write the same output "
                             f"{quote_path(row.output)}; give each row its own output.")
    return rows


def _json_records(path: str, text: str) -> list[dict]:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"manifest {quote_path(path)} is not valid JSON (line {exc.lineno}: {exc.msg}); "
                         "write a list of objects, or use a .csv file.") from None
    if isinstance(data, dict) and isinstance(data.get("rows"), list):
        data = data["rows"]
    if not isinstance(data, list) or not all(isinstance(r, dict) for r in data):
        raise InputError(f"manifest {quote_path(path)} must be a JSON list of objects, one per pair.")
    return data


def _csv_records(path: str, text: str) -> list[dict]:
    reader = csv.DictReader(text.splitlines())
    if not reader.fieldnames:
        raise InputError(f"manifest {quote_path(path)} has no header row; start it with source,target,output.")
    out = []
    for record in reader:
        if None in record:
            raise InputError(f"manifest {quote_path(path)} row {reader.line_num - 1} has more cells than the header; "
                             "quote cells that hold commas.")
        if any((v or "").strip() for v in record.values()):
            out.append({k.strip(): (v or "").strip() for k, v in record.items() if k is not None})
    return out


def _row(path: str, base: str, number: int, record: dict) -> Row:
    where = f"manifest {quote_path(path)} row {number}"
    record = {str(k).strip().replace("-", "_"): v for k, v in record.items()}
    missing = [k for k in ROW_REQUIRED if not str(record.get(k) or "").strip()]
    if missing:
        raise UsageError(f"{where} has no {', '.join(missing)}; give every row source, target and output.")

    def absolute(value) -> str:
        return os.path.normpath(os.path.join(base, os.path.expanduser(str(value))))

    row = Row(number=number, source=absolute(record["source"]), target=absolute(record["target"]),
              output=absolute(record["output"]), args=tuple(row_arguments(record, absolute, where)))
    parser = morph_parser()

    def fail(message: str):  # argparse's own message, raised instead of printed
        raise UsageError(f"{where}: {message}; fix the row.")

    parser.error = fail
    try:  # the ranges and the checks across options, as the row's morph would make them
        from_namespace(MorphOptions, parser.parse_args(row.argv()[1:]))
    except UsageError as exc:
        if exc.message.startswith(where):
            raise
        raise UsageError(f"{where}: {exc.message.rstrip('.')}; fix the row.") from None
    return row
