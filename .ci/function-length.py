#!/usr/bin/env python3
"""No function over 80 lines (CODE_STYLE.md) in library and binary code.

A data table may be longer when the line before its `fn` says why, as
`// long: <reason>`. Test code (tests/, *_tests.rs) is not checked. The
scan counts from the `fn` line to its closing brace, with string and char
literals and line comments blanked so that their braces do not count.
"""
import os
import re
import sys

LIMIT = 80
FN = re.compile(r"\s*(pub(\([^)]*\))?\s+)?(const\s+)?(unsafe\s+)?(async\s+)?(extern\s+\"C\"\s+)?fn\s+(\w+)")


def code(line):
    line = re.sub(r'"([^"\\]|\\.)*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])'", "''", line)
    return line.split("//")[0]


def long_functions(path):
    lines = open(path, encoding="utf-8").read().split("\n")
    for i, text in enumerate(lines):
        m = FN.match(text)
        if not m or text.strip().startswith("//"):
            continue
        depth, started, j = 0, False, i
        while j < len(lines):
            c = code(lines[j])
            for ch in c:
                if ch == "{":
                    depth, started = depth + 1, True
                elif ch == "}":
                    depth -= 1
            if started and depth == 0:
                break
            if not started and c.rstrip().endswith(";"):
                break
            j += 1
        n = j - i + 1
        excused = i > 0 and lines[i - 1].strip().startswith("// long:")
        if started and n > LIMIT and not excused:
            yield i + 1, m.group(7), n


def main():
    found = []
    for root in ["src", "crates", "python/src"]:
        for dirpath, dirs, files in os.walk(root):
            dirs[:] = [d for d in dirs if d not in ("tests", "target")]
            for f in files:
                if f.endswith(".rs") and not f.endswith("_tests.rs"):
                    p = os.path.join(dirpath, f)
                    found += [(p, line, name, n) for line, name, n in long_functions(p)]
    for p, line, name, n in found:
        print(f"{p}:{line}: fn {name} has {n} lines (> {LIMIT}; a table says why with `// long: ...`)", file=sys.stderr)
    if found:
        sys.exit(1)
    print(f"function length: none over {LIMIT} lines")


if __name__ == "__main__":
    main()
