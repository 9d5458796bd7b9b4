#!/usr/bin/env python3
"""The longest functions of C++ sources, by lines from the signature to the closing brace (lambdas count with the
function around them): tools/function_lengths.py [-n N] FILE..."""
import re
import sys

CONTROL = re.compile(r"\b(if|for|while|switch|catch|do|else)\s*(\(|$)")


def strip(text):
    """Comments and string/char literals blanked, newlines kept."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(")" + m.group(1) + '"', i)
            out.append('""' + "\n" * text.count("\n", i, end))
            i = end + len(m.group(1)) + 2
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(path):
    text = strip(open(path).read())
    stack = []  # (kind, start line, name)
    head = ""   # text since the last ; { or }
    line = 1
    head_line = 1
    found = []
    for c in text:
        if c == "\n":
            line += 1
        if c == "{":
            h = " ".join(head.split())
            inside_function = any(k == "function" for k, _, _ in stack)
            if inside_function:
                kind = "block"
            elif re.search(r"\b(namespace|class|struct|enum|union)\b", h) and "(" not in h:
                kind = "scope"
            elif re.search(r"\)\s*(const|override|final|noexcept|mutable|->[^)]*|\s)*$", h) and not CONTROL.search(h) \
                    and not h.endswith("]") and "=" not in h.split("(")[0]:
                kind = "function"
            else:
                kind = "block"
            name = re.findall(r"([\w:~<>]+)\s*\(", h)
            stack.append((kind, head_line, name[0] if name else h[:40]))
            head = ""
            head_line = line
        elif c == "}":
            if stack:
                kind, start, name = stack.pop()
                if kind == "function":
                    found.append((line - start + 1, f"{path}:{start}", name))
            head = ""
            head_line = line
        elif c == ";":
            head = ""
            head_line = line
        else:
            if not head.strip() and not c.isspace():
                head_line = line
            head += c
    return found


def main():
    args = sys.argv[1:]
    count = 5
    if args[:1] == ["-n"]:
        count, args = int(args[1]), args[2:]
    allf = sorted((f for p in args for f in functions(p)), reverse=True)
    for length, where, name in allf[:count]:
        print(f"{length:5d}  {name}  {where}")


if __name__ == "__main__":
    main()
