#!/usr/bin/env python3
"""Compares two result folders file by file, ignoring timings: JSON keys and CSV columns whose name holds
"seconds" (and the "build" facts), text lines that hold wall times. Prints one line per file and exits 1 on a
difference: tools/compare_results.py BEFORE_DIR AFTER_DIR [BEFORE_BINARY AFTER_BINARY] (the binaries' paths, which
paper records in its command line, read as <BIN>)"""
import csv
import io
import json
import re
import sys
from pathlib import Path

TIMING_KEY = re.compile(r"seconds|^time$|_time$|elapsed|wall")
# Lines of reports and logs that state a wall time ("12.3 s", "took 4.5 seconds", "median s").
TIMING_TEXT = re.compile(r"\d+(\.\d+)?\s*(s|min)\b|\bseconds\b|median s")


def strip(value):
    if isinstance(value, dict):
        return {k: strip(v) for k, v in value.items() if not TIMING_KEY.search(k) and k != "build"}
    if isinstance(value, list):
        return [strip(v) for v in value]
    return value


def csv_rows(text):
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return rows
    keep = [i for i, name in enumerate(rows[0]) if not TIMING_KEY.search(name)]
    return [[row[i] for i in keep if i < len(row)] for row in rows]


def text_lines(text):
    return [line for line in text.splitlines() if not TIMING_TEXT.search(line)]


def same(a: Path, b: Path, names_a, names_b):
    """(equal, how compared); names_*: (text, placeholder) pairs replaced before comparing"""
    if a.read_bytes() == b.read_bytes():
        return True, "bytes"
    if a.suffix in (".png", ".gz", ".bin"):
        return False, "bytes"
    ta, tb = a.read_text(errors="replace"), b.read_text(errors="replace")
    for text, placeholder in names_a:
        ta = ta.replace(text, placeholder)
    for text, placeholder in names_b:
        tb = tb.replace(text, placeholder)
    if a.suffix == ".json":
        return strip(json.loads(ta)) == strip(json.loads(tb)), "json without timings"
    if a.suffix == ".jsonl":
        la = [strip(json.loads(l)) for l in ta.splitlines() if l.strip()]
        lb = [strip(json.loads(l)) for l in tb.splitlines() if l.strip()]
        return la == lb, "json lines without timings"
    if a.suffix == ".csv":
        return csv_rows(ta) == csv_rows(tb), "csv without timing columns"
    return text_lines(ta) == text_lines(tb), "text without timing lines"


def main():
    before, after = Path(sys.argv[1]), Path(sys.argv[2])
    names_a, names_b = [(str(before.resolve()), "<DIR>")], [(str(after.resolve()), "<DIR>")]
    if len(sys.argv) == 5:
        names_a.insert(0, (sys.argv[3], "<BIN>"))
        names_b.insert(0, (sys.argv[4], "<BIN>"))
    names = sorted({p.relative_to(before) for p in before.rglob("*") if p.is_file()} |
                   {p.relative_to(after) for p in after.rglob("*") if p.is_file()})
    failures = 0
    for name in names:
        a, b = before / name, after / name
        if not a.exists() or not b.exists():
            print(f"ONLY IN {'after' if b.exists() else 'before'}: {name}")
            failures += 1
            continue
        equal, how = same(a, b, names_a, names_b)
        print(f"{'same' if equal else 'DIFFERENT'} ({how}): {name}")
        failures += not equal
    print(f"{len(names)} files, {failures} different")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
