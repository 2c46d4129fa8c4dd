#!/usr/bin/env python3
"""Lists the longest C++ functions of the project and fails on a process
function over the limit.

    python3 scripts/function_lengths.py [--limit 120] [--most 20] [ROOT]

A function is a brace block opened right after a closing parenthesis (with
const / noexcept / override / a trailing return type between), at namespace
or class level: the bodies of lambdas and of control statements are part of
the function they are in. Its length is the count of lines from the line of
its opening brace to the line of its closing one. Comments, string and
character literals are blanked before the braces are counted.

Process code is every file under an `apps/`, `node/`, `emulator/` or `pil/`
folder and hil_server/src/server.cpp: the programs and the loops they run.
Exit status 1 when a process function is longer than --limit lines.
Registered with ctest as graph.function_lengths.
"""
import argparse
import os
import re
import sys

SOURCE_DIRS = ("rt_sim", "hil_server", "drivers", "controllers", "idl")
PROCESS_DIRS = ("apps", "node", "emulator", "pil")
PROCESS_FILES = ("hil_server/src/server.cpp",)
CONTROL = re.compile(r"\b(if|for|while|switch|catch|do|else)\s*(\(.*\))?\s*$")
SIGNATURE_END = re.compile(
    r"\)\s*(const)?\s*(noexcept)?\s*(override|final)?\s*(->\s*[\w:<>,\s*&]+)?\s*$")
TYPE_HEAD = re.compile(r"^\s*(namespace|struct|class|union|enum)\b|\bextern\s+\"C\"")


def blank(text):
    """The text with comments and literals replaced by spaces, lines kept."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i)); i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j])); i = j
        elif text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            k = text.find("(", i)
            delim = ")" + text[i + 2:k] + '"'
            j = text.find(delim, k)
            j = n if j < 0 else j + len(delim)
            out.append(re.sub(r"[^\n]", " ", text[i:j])); i = j
        elif c in "\"'":
            # A digit separator (1'000) is not a character literal.
            if c == "'" and i > 0 and text[i - 1].isalnum() and i + 1 < n and text[i + 1].isalnum():
                out.append(" "); i += 1; continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(" " * (j - i)); i = j
        else:
            out.append(c); i += 1
    return "".join(out)


def functions(path):
    """(length, first line, signature) of each function body in the file."""
    code = blank(open(path, encoding="utf-8", errors="replace").read())
    code = re.sub(r"(?m)^[ \t]*#.*$", lambda m: " " * len(m.group(0)), code)  # preprocessor lines
    found, stack, head = [], [], ""
    line = 1
    for c in code:
        if c == "\n":
            line += 1
            head += " "
        elif c == "{":
            h = head.strip()
            is_function = (SIGNATURE_END.search(h) and not CONTROL.search(h) and not TYPE_HEAD.search(h)
                           and not any(kind == "function" for kind, _, _ in stack))
            stack.append(("function" if is_function else "block", line, h[-90:]))
            head = ""
        elif c == "}":
            if stack:
                kind, start, sig = stack.pop()
                if kind == "function":
                    found.append((line - start + 1, start, sig))
            head = ""
        elif c == ";":
            head = ""
        else:
            head += c
            head = head[-400:]
    return found


def is_process(rel):
    parts = rel.split(os.sep)
    return rel in PROCESS_FILES or any(p in PROCESS_DIRS for p in parts[:-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", nargs="?", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    ap.add_argument("--limit", type=int, default=120)
    ap.add_argument("--most", type=int, default=20)
    a = ap.parse_args()
    root = os.path.abspath(a.root)
    rows = []
    for d in SOURCE_DIRS:
        for dp, dn, fn in os.walk(os.path.join(root, d)):
            dn[:] = [x for x in dn if x not in ("build", "generated")]
            for f in fn:
                if f.endswith((".cpp", ".hpp", ".h", ".ino", ".cc")):
                    p = os.path.join(dp, f)
                    rel = os.path.relpath(p, root)
                    for length, start, sig in functions(p):
                        rows.append((length, rel, start, sig, is_process(rel)))
    rows.sort(key=lambda r: (-r[0], r[1], r[2]))
    print(f"[functions] the {a.most} longest of {len(rows)} (P: process code, limit {a.limit} lines)")
    for length, rel, start, sig, proc in rows[:a.most]:
        print(f"{length:5d} {'P' if proc else ' '} {rel}:{start}  {sig.strip()[-70:]}")
    over = [r for r in rows if r[4] and r[0] > a.limit]
    for length, rel, start, sig, _ in over:
        print(f"[functions] FAIL: {rel}:{start} is {length} lines (limit {a.limit})", file=sys.stderr)
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
