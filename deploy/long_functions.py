#!/usr/bin/env python3
"""Lists the C++ functions longer than a limit (STYLE.md: 80 lines) and whether each has its reason.

  python3 deploy/long_functions.py [--limit 80] [--check] PATH...

PATH: files or folders (their .cc and .h files). A function is a body opened at namespace or class
scope after a parameter list; its length counts from the first line of its signature to its
closing brace. Its reason is a comment line `// Over 80 lines: <why>` in the comment block right
above the signature. Prints `lines file:line name [reason]`, longest first; with --check, exits 1
when a function over the limit has no reason.
"""
import argparse
import os
import re
import sys

REASON = re.compile(r"//\s*Over \d+ lines:\s*\S")
CONTROL = re.compile(r"\b(if|for|while|switch|catch|do|else|return)\s*(\(|$)")


def strip(text):
    """Comments, strings and characters blanked to spaces, newlines kept (so lines still count)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(")" + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            # A digit separator (50'000) is no character literal.
            if c == "'" and i > 0 and text[i - 1].isalnum():
                out.append(c)
                i += 1
                continue
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(path):
    """(start line, end line, name) of each function defined at namespace or class scope."""
    with open(path, encoding="utf-8") as f:
        raw = f.read()
    code = strip(raw)
    code = re.sub(r"(?m)^[ \t]*#.*$", lambda m: " " * len(m.group(0)), code)  # preprocessor
    found = []
    scopes = []  # "ns", "class", "fn", "other"
    head_start = 0  # where the declaration before the next brace begins
    i = 0
    while i < len(code):
        c = code[i]
        if c in ";":
            head_start = i + 1
        elif c == "{":
            head = code[head_start:i]
            words = head.strip()
            in_fn = "fn" in scopes or "other" in scopes
            if in_fn:
                kind = "other"
            elif re.search(r"\b(namespace|extern)\b", words) and "(" not in words:
                kind = "ns"
            elif re.search(r"\b(class|struct|union|enum)\b[^()]*$", words):
                kind = "class"
            elif ")" in words and not CONTROL.search(words) and not words.endswith("="):
                kind = "fn"
                name = re.findall(r"([~\w:<>]+)\s*\(", words)
                start = code.count("\n", 0, head_start + len(head) - len(head.lstrip())) + 1
                found.append([start, None, name[0] if name else "?", len(scopes)])
            else:
                kind = "other"
            scopes.append(kind)
            head_start = i + 1
        elif c == "}":
            if scopes:
                kind = scopes.pop()
                if kind == "fn":
                    for entry in reversed(found):
                        if entry[1] is None and entry[3] == len(scopes):
                            entry[1] = code.count("\n", 0, i) + 1
                            break
            head_start = i + 1
        elif c == ":" and code.startswith(("public:", "private:", "protected:"),
                                           max(0, i - 9)) and code[i + 1:i + 2] != ":":
            head_start = i + 1
        i += 1
    lines = raw.split("\n")
    result = []
    for start, end, name, _ in found:
        if end is None:
            continue
        k = start - 2
        reason = ""
        while k >= 0 and lines[k].strip().startswith("//"):
            if REASON.search(lines[k]):
                reason = lines[k].strip()
            k -= 1
        if REASON.search(lines[start - 1]):
            reason = lines[start - 1][lines[start - 1].index("//"):].strip()
        result.append((end - start + 1, start, name, reason))
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=80)
    parser.add_argument("--check", action="store_true")
    parser.add_argument("paths", nargs="+")
    args = parser.parse_args()
    files = []
    for p in args.paths:
        if os.path.isdir(p):
            for root, _, names in os.walk(p):
                files += [os.path.join(root, n) for n in names if n.endswith((".cc", ".h"))]
        else:
            files.append(p)
    rows = []
    for f in sorted(files):
        rows += [(n, f, s, name, reason) for n, s, name, reason in functions(f) if n > args.limit]
    rows.sort(key=lambda r: (-r[0], r[1], r[2]))
    missing = 0
    for n, f, s, name, reason in rows:
        print(f"{n:4d} {f}:{s} {name}" + (f"  [{reason}]" if reason else ""))
        missing += not reason
    print(f"{len(rows)} function(s) over {args.limit} lines, {missing} without a reason")
    return 1 if args.check and missing else 0


if __name__ == "__main__":
    sys.exit(main())
