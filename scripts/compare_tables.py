#!/usr/bin/env python3
"""Compares two snapshots written by scripts/tables_snapshot.sh, table by table.

Every Parquet file of BEFORE must exist in AFTER with the same rows, and every column of BEFORE
must exist in AFTER with identical values (NaN equals NaN; floats within --rel of themselves,
or within --col-rel of their column's largest |value|; both default 0 = bit-identical). Non-float
columns (counts, flags, labels, verdicts) must be equal in any case. At the end the largest
float difference relative to its column's largest |value| is printed. Columns that exist only in AFTER are listed, not failed (a refactor may add
columns such as error_kind). Exit 0 when everything matches, 1 otherwise.

Usage: python3 scripts/compare_tables.py BEFORE AFTER [--rel 1e-12] [--col-rel 1e-9]
Needs pyarrow (pip install pyarrow).
"""
import argparse
import math
import pathlib
import sys

import pyarrow.parquet as pq


# (largest |a − b| / column's largest |a|, where) over every float compared.
WORST = [0.0, ""]


def same(a, b, rel, col_scale=0.0, col_rel=0.0):
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) and math.isnan(b):
            return True
        if a == b:
            return True
        if math.isnan(a) or math.isnan(b) or math.isinf(a) or math.isinf(b):
            return False
        return (rel > 0 and abs(a - b) <= rel * max(abs(a), abs(b))) or (
            col_rel > 0 and abs(a - b) <= col_rel * col_scale)
    return a == b


def column_scale(values):
    finite = [abs(v) for v in values if isinstance(v, float) and math.isfinite(v)]
    return max(finite, default=0.0)


def note_worst(ca, cb, scale, where):
    for x, y in zip(ca, cb):
        if isinstance(x, float) and isinstance(y, float) and math.isfinite(x) and math.isfinite(y) \
                and x != y and scale > 0 and abs(x - y) / scale > WORST[0]:
            WORST[0], WORST[1] = abs(x - y) / scale, where


def compare_table(fa, fb, rel, col_rel=0.0):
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
        scale = column_scale(ca)
        note_worst(ca, cb, scale, f"{fa.parent.name}/{fa.name} {name}")
        # A Float64 1.0/0.0 column may become Boolean: compare as numbers.
        bad = [i for i, (x, y) in enumerate(zip(ca, cb))
               if not same(float(x) if isinstance(x, bool) else x,
                           float(y) if isinstance(y, bool) else y, rel, scale, col_rel)]
        if bad:
            i = bad[0]
            problems.append(f"column {name}: {len(bad)} values differ, first at row {i}: {ca[i]!r} -> {cb[i]!r}")
    return problems, added


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--rel", type=float, default=0.0)
    ap.add_argument("--col-rel", type=float, default=0.0)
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
        out = compare_table(fa, fb, args.rel, args.col_rel)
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
    if WORST[0] > 0:
        print(f"largest float difference: {WORST[0]:.3g} of its column's largest |value| ({WORST[1]})")
    print(f"{len(files) - failed} of {len(files)} tables identical")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
