#!/usr/bin/env python3
"""Checks that the repository's documentation stands alone: every reference resolves inside it.

Usage: tests/check_doc_references.py [SOURCE_DIR]   (default: the folder above this script)

Fails (exit 1, one line per fault) when a tracked file
  - names the documentation folder of another tree (`shared` followed by `/docs`, or a path
    climbing out of the repository into a `shared` folder);
  - names `docs/<name>.md` and that file is not tracked in the repository;
and when, in README.md and docs/*.md,
  - a bare `<name>.md` (the pages name each other so) is neither in docs/ nor at the top level;
  - a relative Markdown link `[text](target)` or image `![alt](target)` does not resolve to a
    tracked file or a folder holding one (the target read relative to the page, without its
    `#anchor`; a target climbing out of the repository resolves to nothing in it).
The tracked files are those `git ls-files` lists; outside a git checkout, every file below
SOURCE_DIR except build/ and out/. Standard library only.
"""
import os
import re
import subprocess
import sys

root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), ".."))

# Built from parts, so that this file does not name them itself.
FORBIDDEN = ["shared" + "/docs", "../" + "shared"]
DOCS_REF = re.compile(r"(?<![A-Za-z0-9_.-])docs/([A-Za-z0-9_-]+)\.md\b")
BARE_MD = re.compile(r"(?<![A-Za-z0-9_./-])([A-Za-z0-9_-]+\.md)\b")
LINK = re.compile(r"!?\[[^\]\n]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def tracked_files():
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "-z"], check=True, capture_output=True).stdout
        files = [f for f in out.decode().split("\0") if f]
        if files:
            return files
    except (OSError, subprocess.CalledProcessError):
        pass
    files = []
    for d, subdirs, names in os.walk(root):
        rel = os.path.relpath(d, root)
        if rel == ".":
            subdirs[:] = [s for s in subdirs if s not in ("build", "out", ".git")]
        files += [os.path.normpath(os.path.join(rel, n)) for n in names]
    return files


def read_text(rel):
    try:
        with open(os.path.join(root, rel), "rb") as f:
            data = f.read()
    except OSError:
        return None
    if b"\0" in data:
        return None  # binary
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


faults = []
files = tracked_files()
known = set(files)
for f in files:  # and every folder that holds one
    d = os.path.dirname(f)
    while d and d not in known:
        known.add(d)
        d = os.path.dirname(d)


def in_repo(rel):
    """Whether the repository-relative path `rel` is a tracked file or a folder holding one."""
    rel = os.path.normpath(rel)
    return rel == "." or rel in known

pages = [f for f in files if f == "README.md" or (f.startswith("docs/") and f.endswith(".md") and f.count("/") == 1)]
for rel in files:
    text = read_text(rel)
    if text is None:
        continue
    for n, line in enumerate(text.splitlines(), 1):
        where = f"{rel}:{n}"
        for bad in FORBIDDEN:
            if bad in line:
                faults.append(f"{where}: refers outside the repository ({bad!r})")
        for m in DOCS_REF.finditer(line):
            if not in_repo(f"docs/{m.group(1)}.md"):
                faults.append(f"{where}: docs/{m.group(1)}.md is not in the repository")
        if rel not in pages:
            continue
        for m in BARE_MD.finditer(line):
            name = m.group(1)
            if not (in_repo(f"docs/{name}") or in_repo(name)):
                faults.append(f"{where}: {name} is neither in docs/ nor at the top level")
        for m in LINK.finditer(line):
            target = m.group(1).strip("<>")
            if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
                continue  # a URL or an anchor in the same page
            path = target.split("#", 1)[0]
            if not path:
                continue
            if not in_repo(os.path.join(os.path.dirname(rel), path)):
                faults.append(f"{where}: link target {target} does not resolve to a file in the repository")

for f in faults:
    print(f)
print(f"{len(files)} files, {len(pages)} pages checked: {len(faults)} faults")
sys.exit(1 if faults else 0)
