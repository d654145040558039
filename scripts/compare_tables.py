#!/usr/bin/env python3
"""Compares two snapshots written by scripts/tables_snapshot.sh, table by table.

Every Parquet file of BEFORE must exist in AFTER with the same rows, and every column of BEFORE
must exist in AFTER with identical values (NaN equals NaN; floats within --rel, default 0 =
bit-identical). Columns that exist only in AFTER are listed, not failed (a refactor may add
columns such as error_kind). Exit 0 when everything matches, 1 otherwise.

Usage: python3 scripts/compare_tables.py BEFORE AFTER [--rel 1e-12]
Needs pyarrow (pip install pyarrow).
"""
import argparse
import math
import pathlib
import sys

import pyarrow.parquet as pq


def same(a, b, rel):
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) and math.isnan(b):
            return True
        if a == b:
            return True
        return rel > 0 and abs(a - b) <= rel * max(abs(a), abs(b))
    return a == b


def compare_table(fa, fb, rel):
    ta, tb = pq.read_table(fa), pq.read_table(fb)
    problems = []
    if ta.num_rows != tb.num_rows:
        return [f"rows {ta.num_rows} -> {tb.num_rows}"]
    added = [c for c in tb.column_names if c not in ta.column_names]
    for name in ta.column_names:
        if name not in tb.column_names:
            problems.append(f"column {name} missing")
            continue
        ca, cb = ta.column(name).to_pylist(), tb.column(name).to_pylist()
        # A Float64 1.0/0.0 column may become Boolean: compare as numbers.
        bad = [i for i, (x, y) in enumerate(zip(ca, cb))
               if not same(float(x) if isinstance(x, bool) else x,
                           float(y) if isinstance(y, bool) else y, rel)]
        if bad:
            i = bad[0]
            problems.append(f"column {name}: {len(bad)} values differ, first at row {i}: {ca[i]!r} -> {cb[i]!r}")
    return problems, added


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--rel", type=float, default=0.0)
    args = ap.parse_args()
    before, after = pathlib.Path(args.before), pathlib.Path(args.after)
    failed = 0
    files = sorted(before.glob("*/*.parquet"))
    if not files:
        print(f"no tables under {before}")
        return 1
    for fa in files:
        rel_path = fa.relative_to(before)
        fb = after / rel_path
        if not fb.exists():
            print(f"FAIL {rel_path}: missing in {after}")
            failed += 1
            continue
        out = compare_table(fa, fb, args.rel)
        if isinstance(out, list):
            problems, added = out, []
        else:
            problems, added = out
        note = f" (new columns: {', '.join(added)})" if added else ""
        if problems:
            failed += 1
            print(f"FAIL {rel_path}{note}")
            for p in problems:
                print(f"     {p}")
        else:
            print(f"ok   {rel_path}{note}")
    print(f"{len(files) - failed} of {len(files)} tables identical")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
