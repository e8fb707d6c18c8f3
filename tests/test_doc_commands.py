#!/usr/bin/python3
"""The bdem commands of README.md and docs/*.md run as written: every `bdem check` command is run
as it stands; every `bdem run` command's scene, with its --set overrides, passes `bdem check`,
and where the overrides change the generated specimen ([specimen] keys), the specimen is generated
with them (the scene's specimen and a one-step run stage), so that an example of a reduced size
or another seed does not stop with "the packing jams first" when a user runs it.

Usage: test_doc_commands.py BDEM REPO WORKDIR
"""
import glob
import os
import re
import shlex
import subprocess
import sys

BDEM, REPO, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
ENV = dict(os.environ, OMPI_MCA_ess_singleton_isolated="1", OMPI_MCA_btl="self", OMPI_MCA_pml="ob1")
os.makedirs(WORK, exist_ok=True)


def commands():
    """(file, line number, argument list after `bdem`) of every bdem command in a sh block."""
    for path in [os.path.join(REPO, "README.md")] + sorted(glob.glob(os.path.join(REPO, "docs", "*.md"))):
        block = False
        for n, line in enumerate(open(path, encoding="utf-8"), 1):
            if line.startswith("```"):
                block = line.strip() in ("```sh", "```bash") if not block else False
                continue
            if not block or "$(" in line:
                continue
            text = re.sub(r"\s+#.*$", "", line.strip())
            try:
                words = shlex.split(text)
            except ValueError:
                continue
            for k, w in enumerate(words):
                if w == "bdem" or w.endswith("/drivers/bdem"):
                    yield os.path.relpath(path, REPO), n, words[k + 1:]
                    break


def bdem(args, cwd):
    return subprocess.run([BDEM] + args, cwd=cwd, capture_output=True, text=True, env=ENV)


failures, checked, generated = [], 0, 0
for where, n, args in commands():
    if not args or args[0] not in ("run", "check"):
        continue
    scene = next((a for a in args[1:] if not a.startswith("-")), None)
    if scene is None or not os.path.exists(os.path.join(REPO, scene)):
        continue  # a placeholder (SCENE) or a scene the user writes
    sets = [args[k + 1] for k, a in enumerate(args) if a == "--set" and k + 1 < len(args)]
    check = ["check", scene] + sum((["--set", s] for s in sets), [])
    r = bdem(check, REPO)
    checked += 1
    if r.returncode != 0:
        failures.append(f"{where}:{n}: bdem {' '.join(check)}: exit {r.returncode}: {r.stderr.strip()}")
        continue
    if args[0] == "run" and any(s.startswith("specimen.") for s in sets):
        # The scene's specimen, generated with the overrides, and one step.
        text = open(os.path.join(REPO, scene)).read()
        head = text[:text.index("[[stages]]")] if "[[stages]]" in text else text
        head = re.sub(r"(?m)^snapshot_strains\s*=.*$", "", head)
        d = os.path.join(WORK, f"gen_{generated}")
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, "scene.toml"), "w") as f:
            f.write(head + '\n[[stages]]\nkind = "run"\nsteps = 1\n')
        g = bdem(["run", "scene.toml", "--out", "out", "--overwrite", "-q"] + sum((["--set", s] for s in sets), []), d)
        generated += 1
        if g.returncode != 0:
            failures.append(f"{where}:{n}: the specimen of bdem {' '.join(args)} (generated with its --set): "
                            f"exit {g.returncode}: {g.stderr.strip()}")

print(f"{checked} commands checked, {generated} specimens generated")
if checked < 3:
    failures.append(f"only {checked} bdem commands found in README.md and docs/*.md")
if failures:
    sys.exit("\n".join(failures))
