#!/usr/bin/env python3
"""Checks that a regenerated CSV differs from the old one only by added columns.

Usage: check_added_columns.py OLD.csv NEW.csv [OLD.csv NEW.csv ...]

Every column of OLD must appear in NEW, in the same order, with every cell byte-identical;
the same number of rows; the columns of NEW that OLD lacks are listed.
"""
import csv
import sys


def read(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.reader(f))


def check(old_path, new_path):
    old, new = read(old_path), read(new_path)
    if len(old) != len(new):
        return f"{new_path}: {len(new)} rows, was {len(old)}"
    oh, nh = old[0], new[0]
    pos = [nh.index(c) if c in nh else None for c in oh]
    if None in pos:
        return f"{new_path}: columns lost: {[c for c, p in zip(oh, pos) if p is None]}"
    if pos != sorted(pos):
        return f"{new_path}: old columns reordered"
    for r, (o, n) in enumerate(zip(old, new)):
        if len(n) != len(nh):
            return f"{new_path}: row {r} has {len(n)} fields, header {len(nh)}"
        for c, p in zip(range(len(oh)), pos):
            if o[c] != n[p]:
                return f"{new_path}: row {r} column {oh[c]}: {o[c]!r} -> {n[p]!r}"
    added = [c for c in nh if c not in oh]
    print(f"{new_path}: {len(new) - 1} rows identical; added {len(added)} columns: {' '.join(added)}")
    return None


def main(args):
    if len(args) % 2 or not args:
        sys.exit(__doc__)
    errors = [e for e in (check(a, b) for a, b in zip(args[::2], args[1::2])) if e]
    for e in errors:
        print("FAIL", e)
    sys.exit(1 if errors else 0)


if __name__ == "__main__":
    main(sys.argv[1:])
