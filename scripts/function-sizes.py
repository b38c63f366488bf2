#!/usr/bin/env python3
"""Lists the functions of Rust files that are longer than a number of lines or take more than a
number of parameters (`self` counts as one), test code (from a file's first `#[cfg(test)]` on)
left out.

    scripts/function-sizes.py [--max-lines 120] [--max-params 7] [PATH ...]   (default: src/mission)

Exits 1 when a function is over either bound, 0 otherwise.
"""
import argparse
import pathlib
import re
import sys

FN = re.compile(r"^\s*(?:pub(?:\([^)]*\))?\s+)?(?:const\s+)?(?:async\s+)?(?:unsafe\s+)?fn\s+(\w+)")


def strip_strings(line):
    """The line without string and char literals and without its comment."""
    line = re.sub(r'"(?:\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(?:\\.|[^'\\])'", "' '", line)
    i = line.find("//")
    return line if i < 0 else line[:i]


def functions(path):
    lines = path.read_text().splitlines()
    code = []
    for line in lines:
        if line.strip().startswith("#[cfg(test)]"):
            break
        code.append(strip_strings(line))
    i = 0
    while i < len(code):
        m = FN.match(code[i])
        if not m:
            i += 1
            continue
        # The signature runs to the `{` that opens the body (or a `;`: a declaration).
        sig, j = "", i
        while j < len(code):
            sig += code[j] + "\n"
            if "{" in code[j] or code[j].rstrip().endswith(";"):
                break
            j += 1
        if "{" not in code[j]:
            i = j + 1
            continue
        depth, k = 0, j
        while k < len(code):
            depth += code[k].count("{") - code[k].count("}")
            if depth <= 0 and k >= j:
                break
            k += 1
        yield m.group(1), i + 1, k - i + 1, params(sig)
        i += 1


def params(sig):
    name = re.search(r"\bfn\s+\w+", sig)
    start = sig.find("(", name.end() if name else 0)
    if start < 0:
        return 0
    depth, count, cur = 0, 0, ""
    for c in sig[start:]:
        if c in "(<[":
            depth += 1
        elif c in ")>]":
            depth -= 1
            if depth == 0:
                break
        if c == "," and depth == 1:
            count += cur.strip() != ""
            cur = ""
        elif depth >= 1 and not (depth == 1 and c == "("):
            cur += c
    return count + (cur.strip() != "")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-lines", type=int, default=120)
    ap.add_argument("--max-params", type=int, default=7)
    ap.add_argument("paths", nargs="*", default=["src/mission"])
    a = ap.parse_args()
    over, seen = [], 0
    for root in a.paths:
        root = pathlib.Path(root)
        files = [root] if root.is_file() else sorted(root.rglob("*.rs"))
        for f in files:
            for name, line, length, n in functions(f):
                seen += 1
                if length > a.max_lines or n > a.max_params:
                    over.append(f"{f}:{line}: fn {name}: {length} lines, {n} parameters")
    print(f"{seen} functions read; {len(over)} over {a.max_lines} lines or {a.max_params} parameters")
    for o in over:
        print("  " + o)
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
