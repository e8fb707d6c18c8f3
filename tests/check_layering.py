#!/usr/bin/python3
"""The layers of bdem, checked in the sources and in the build's link graph.

Usage: /usr/bin/python3 tests/check_layering.py SOURCE_DIR [LINK_GRAPH]
       /usr/bin/python3 tests/check_layering.py --self-test

The arrows (README.md, "Layout"): core knows only itself; parallel knows core; io knows core and
parallel; drivers know everything. Benchmarks build engines from core and read scenes with
io/scene.hpp. The core's unit tests (the target of tests/core/CMakeLists.txt) and the
installed-package consumer (tests/consumer) know only core; the other tests know every layer.

1. Includes: every `#include "..."` of a file under core/, parallel/, io/, drivers/, benchmarks/
   and tests/ is resolved as the compiler does (beside the including file, then from the source
   root) and must name a file of a folder the including folder may include (INCLUDES);
   "bdem/version.hpp", generated into the build, may be included by every layer. Every
   `#include <...>` of a third-party library's header must be of a library the folder may use
   (USES): no MPI, METIS, HDF5, TOML, CLI11, fmt, JSON or Eigen header in core/. A source file
   that a target of another folder compiles (LINK_GRAPH's "sources" lines: tests/test_pair_simd.cpp
   in the core's test binary) must keep the rules of that folder too, and so must the headers of
   tests/ it includes (tests/support.hpp).
2. Links (LINK_GRAPH, written by the configuration: per target, "TARGET<TAB>FOLDER<TAB>KIND<TAB>
   items separated by ;", KIND link, interface or sources): a target of a folder links only bdem
   targets of folders it may include and external libraries it may use. A library exports (links
   PUBLIC) a third-party library only if one of its folder's headers includes a header of it, so
   that what links the library is not handed a library it does not need; bdem_core exports no
   library. An external library that is not in LIBRARIES is reported, so that the table is kept
   complete.

Prints one line per violation and exits 1 if there is any, else prints a one-line summary and
exits 0. --self-test runs the check on a made-up tree with one violation of each kind and exits 1
unless every one is reported.
"""
import fnmatch
import os
import re
import sys
import tempfile

# Folder (or file) -> the folders and single files whose headers its files may include.
INCLUDES = {
    "core": {"core"},
    "parallel": {"core", "parallel"},
    "io": {"core", "parallel", "io"},
    "drivers": {"core", "parallel", "io", "drivers"},
    "benchmarks": {"core", "io/scene.hpp", "benchmarks"},
    "tests/core": {"core", "tests"},  # tests/ headers only under these same rules (check_file)
    "tests/consumer": {"core"},
    "tests": {"core", "parallel", "io", "drivers", "tests"},
}
GENERATED = {"bdem/version.hpp"}  # configured into the build tree, a constant of no layer

# Third-party libraries: their headers (fnmatch patterns of what stands between <>) and the
# prefixes of their CMake targets.
LIBRARIES = {
    "MPI": (("mpi.h", "mpi/*"), ("MPI::",)),
    "METIS": (("metis.h",), ("METIS::",)),
    "HDF5": (("hdf5.h", "hdf5_hl.h", "H5*.h"), ("HDF5::",)),
    "toml11": (("toml.hpp", "toml/*", "toml11/*"), ("toml11::",)),
    "CLI11": (("CLI/*",), ("CLI11::",)),
    "fmt": (("fmt/*",), ("fmt::",)),
    "nlohmann_json": (("nlohmann/*",), ("nlohmann_json::",)),
    "Eigen": (("Eigen/*", "unsupported/Eigen/*"), ("Eigen3::",)),
    "Catch2": (("catch2/*",), ("Catch2::",)),
}
ALL_BUT_TESTING = set(LIBRARIES) - {"Catch2"}

# Folder -> the third-party libraries its files may include and its targets may link.
USES = {
    "core": set(),
    "parallel": {"MPI", "METIS"},
    "io": {"MPI", "HDF5", "toml11", "fmt"},
    "drivers": ALL_BUT_TESTING,
    "benchmarks": {"fmt"},
    "tests/core": {"Catch2", "Eigen"},
    "tests/consumer": set(),
    "tests": set(LIBRARIES),
}

SOURCE_SUFFIXES = (".hpp", ".cpp", ".h", ".cc", ".hpp.in")
HEADER_SUFFIXES = (".hpp", ".h", ".hpp.in")
LAYERS = ("core", "parallel", "io", "drivers")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def folder_of(rel, keys):
    """The one of `keys` (folders or files) that is rel itself or its longest folder prefix, or None."""
    best = None
    for key in keys:
        if (rel == key or rel.startswith(key + "/")) and (best is None or len(key) > len(best)):
            best = key
    return best


# Folder -> the folders whose targets its targets may link, where these are not the folders it may
# include: the core's tests include headers of tests/ (kept to their rules) but link no test library.
LINKS = {"tests/core": {"core"}}


def link_folders(mine):
    """The folders whose targets the targets of folder `mine` may link: LINKS, or those it may
    include and the folder of each single file it may include (its target holds that file)."""
    if mine in LINKS:
        return LINKS[mine]
    return {k if not os.path.splitext(k)[1] else os.path.dirname(k) for k in INCLUDES[mine]}


def library_of_header(name):
    for lib, (headers, _) in LIBRARIES.items():
        if any(fnmatch.fnmatchcase(name, pat) for pat in headers):
            return lib
    return None


def library_of_target(name):
    for lib, (_, prefixes) in LIBRARIES.items():
        if name.startswith(prefixes):
            return lib
    return None


def source_files(root):
    for top in sorted(INCLUDES):
        if "/" in top:
            continue  # tests/core and tests/consumer are walked with tests
        base = os.path.join(root, top)
        for dirpath, dirnames, files in os.walk(base):
            dirnames.sort()
            for f in sorted(files):
                if f.endswith(SOURCE_SUFFIXES):
                    yield os.path.relpath(os.path.join(dirpath, f), root).replace(os.sep, "/")


def resolve(root, rel, name):
    """The file of the source tree that `#include "name"` in rel names, as the compiler finds it."""
    beside = os.path.normpath(os.path.join(os.path.dirname(rel), name)).replace(os.sep, "/")
    if os.path.isfile(os.path.join(root, beside)):
        return beside
    if os.path.isfile(os.path.join(root, name)):
        return os.path.normpath(name).replace(os.sep, "/")
    return None


def check_file(root, rel, mine, problem, seen, header_libs=None, via=""):
    """Checks the includes of rel under the rules of folder `mine` (via: why these rules, if they
    are not those of rel's folder). A header outside the layers' folders that rel includes
    (tests/support.hpp) is checked under these rules too if its folder's rules are others, once
    per rules (seen: the (file, rules) pairs done). header_libs, if given, collects per folder the
    third-party libraries its headers include."""
    with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
        lines = f.readlines()
    suffix = f" ({via})" if via else ""
    for no, line in enumerate(lines, start=1):
        m = INCLUDE.match(line)
        if not m:
            continue
        where = f"{rel}:{no}"
        kind, name = m.groups()
        if kind == '"':
            target = resolve(root, rel, name)
            if target is None:
                if name not in GENERATED:
                    problem(where, f'#include "{name}" names no file of the source tree')
                continue
            allowed = INCLUDES[mine]
            if folder_of(target, allowed) is None:
                problem(where, f"{mine}/ may not include {target}; {mine}/ includes only "
                               f"{', '.join(sorted(allowed))}{suffix}")
            elif (target.split("/")[0] not in LAYERS and folder_of(target, INCLUDES) != mine
                  and (target, mine) not in seen):
                seen.add((target, mine))
                check_file(root, target, mine, problem, seen, None,
                           f"included from {rel}" + (f", {via}" if via else ""))
        else:
            lib = library_of_header(name)
            if lib is None:
                continue
            if lib not in USES[mine]:
                problem(where, f"{mine}/ may not include <{name}> ({lib}); "
                               f"{mine}/ uses {', '.join(sorted(USES[mine])) or 'no third-party library'}{suffix}")
            if header_libs is not None and rel.endswith(HEADER_SUFFIXES):
                header_libs.setdefault(mine, set()).add(lib)


def check_includes(root, problem, graph=None, header_libs=None):
    """Checks every include of every source file under the rules of its folder, and each source of
    a target of the link graph under the rules of the target's folder too; returns the number of
    files read."""
    count = 0
    seen = set()
    for rel in source_files(root):
        count += 1
        check_file(root, rel, folder_of(rel, INCLUDES), problem, seen, header_libs)
    for target, (folder, kinds) in sorted((graph or {}).items()):
        mine = folder_of(folder, INCLUDES)
        if mine is None:
            continue
        for src in kinds.get("sources", []):
            if src.endswith(SOURCE_SUFFIXES) and folder_of(src, INCLUDES) != mine and (src, mine) not in seen:
                seen.add((src, mine))
                check_file(root, src, mine, problem, seen, None, f"compiled into {target}")
    return count


def read_link_graph(path, problem):
    """{target: (folder, {"link": [...], "interface": [...], "sources": [...]})} from the
    configuration's file; the sources relative to the source root."""
    graph = {}
    with open(path, encoding="utf-8") as f:
        for no, line in enumerate(f, start=1):
            fields = line.rstrip("\n").split("\t")
            if len(fields) != 4 or fields[2] not in ("link", "interface", "sources"):
                problem(f"{path}:{no}", "not TARGET<TAB>FOLDER<TAB>link|interface|sources<TAB>ITEMS")
                continue
            target, folder, kind, items = fields
            names = [x for x in items.split(";") if x and not x.endswith("-NOTFOUND")]
            if kind == "interface":
                # A static library's private dependencies appear in its interface as
                # $<LINK_ONLY:x>: linked into what links it, but not exported to its compilation.
                names = [x for x in names if not x.startswith("$<LINK_ONLY:")]
            graph.setdefault(target, (folder, {}))[1][kind] = names
    return graph


def check_links(graph, header_libs, problem):
    """Checks every target of the link graph; returns the number of targets."""
    for target, (folder, kinds) in sorted(graph.items()):
        mine = folder_of(folder, INCLUDES)
        if mine is None:
            continue  # a target outside the layers' folders
        where = f"target {target} ({folder}/)"
        for name in kinds.get("link", []):
            if name in graph:
                theirs = graph[name][0]
                if folder_of(theirs, link_folders(mine)) is None:
                    problem(where, f"links {name} of {theirs}/; {mine}/ may link only targets of "
                                   f"{', '.join(sorted(link_folders(mine)))}")
                continue
            lib = library_of_target(name)
            if lib is None:
                problem(where, f"links {name}, a library this check does not know (add it to LIBRARIES)")
            elif lib not in USES[mine]:
                problem(where, f"links {name} ({lib}); {mine}/ uses "
                               f"{', '.join(sorted(USES[mine])) or 'no third-party library'}")
        if mine == "core" and kinds.get("interface"):
            problem(where, f"exports {', '.join(kinds['interface'])} to what links it; the core exports "
                           "no library")
            continue
        for name in kinds.get("interface", []):
            lib = library_of_target(name)
            if lib is not None and lib not in header_libs.get(mine, set()):
                problem(where, f"exports {name} ({lib}) to what links it, but no header of {mine}/ "
                               f"includes {lib}: link it PRIVATE")
    return len(graph)


class Problems:
    def __init__(self, quiet=False):
        self.lines = []
        self.quiet = quiet

    def __call__(self, where, what):
        self.lines.append(f"{where}: {what}")
        if not self.quiet:
            print(self.lines[-1])


def check(root, graph_file, problem):
    """Both checks; returns the numbers of files and of targets."""
    graph = read_link_graph(graph_file, problem) if graph_file else {}
    header_libs = {}
    files = check_includes(root, problem, graph, header_libs)
    targets = check_links(graph, header_libs, problem) if graph_file else 0
    return files, targets


def run(root, graph):
    problem = Problems()
    files, targets = check(root, graph, problem)
    if problem.lines:
        print(f"check_layering.py: {len(problem.lines)} layering violation"
              f"{'s' if len(problem.lines) > 1 else ''} in {root}")
        return 1
    print(f"layering: {files} source files" + (f" and {targets} targets" if graph else "") + ": no violation")
    return 0


def self_test():
    """A tree that breaks each rule once, and one that breaks none."""
    files = {
        "core/a.hpp": '#pragma once\n#include <vector>\n#include "core/b.hpp"\n',
        "core/b.hpp": "#pragma once\n",
        "core/bad.cpp": '#include "drivers/d.hpp"\n#include <mpi.h>\n#include <toml.hpp>\n#include <Eigen/Dense>\n',
        "parallel/p.cpp": '#include "core/a.hpp"\n#include <mpi.h>\n#include "io/i.hpp"\n#include <metis.h>\n',
        "io/i.hpp": '#include "parallel/p.hpp"\n#include "bdem/version.hpp"\n#include <H5Fpublic.h>\n',
        "parallel/p.hpp": "#pragma once\n#include <mpi.h>\n",
        "io/j.cpp": '#include "drivers/d.hpp"\n#include "missing.hpp"\n',
        "drivers/d.hpp": '#include "io/i.hpp"\n#include <CLI/CLI.hpp>\n',
        "benchmarks/b.cpp": '#include "io/scene.hpp"\n#include "io/i.hpp"\n#include <fmt/format.h>\n',
        "io/scene.hpp": "#pragma once\n",
        "tests/support.hpp": "#pragma once\n#include <vector>\n",
        "tests/helpers.hpp": '#pragma once\n#include "drivers/d.hpp"\n#include <fmt/format.h>\n',
        "tests/t.cpp": '#include "support.hpp"\n#include "helpers.hpp"\n#include "drivers/d.hpp"\n#include <catch2/catch.hpp>\n',
        "tests/u.cpp": '#include "core/a.hpp"\n#include "support.hpp"\n#include "io/i.hpp"\n#include <catch2/catch.hpp>\n',
        "tests/core/c.cpp": '#include "core/a.hpp"\n#include "../support.hpp"\n#include "../helpers.hpp"\n#include <Eigen/Dense>\n',
    }
    expected = [
        "core/bad.cpp:1: core/ may not include drivers/d.hpp",
        "core/bad.cpp:2: core/ may not include <mpi.h> (MPI)",
        "core/bad.cpp:3: core/ may not include <toml.hpp> (toml11)",
        "core/bad.cpp:4: core/ may not include <Eigen/Dense> (Eigen)",
        "parallel/p.cpp:3: parallel/ may not include io/i.hpp",
        "io/j.cpp:1: io/ may not include drivers/d.hpp",
        'io/j.cpp:2: #include "missing.hpp" names no file',
        "benchmarks/b.cpp:2: benchmarks/ may not include io/i.hpp",
        # A test of the core's binary that lives in tests/, and a tests/ header the core's tests include.
        "tests/u.cpp:3: tests/core/ may not include io/i.hpp; tests/core/ includes only core, tests "
        "(compiled into bdem_core_tests)",
        "tests/helpers.hpp:2: tests/core/ may not include drivers/d.hpp; tests/core/ includes only core, "
        "tests (included from tests/core/c.cpp)",
        "tests/helpers.hpp:3: tests/core/ may not include <fmt/format.h> (fmt)",
        "target bdem_core (core/): links MPI::MPI_CXX (MPI)",
        "target bdem_core (core/): links Eigen3::Eigen (Eigen)",
        "target bdem_core (core/): exports Eigen3::Eigen",
        "target bdem_parallel (parallel/): exports METIS::METIS (METIS) to what links it, but no header",
        "target bdem_io (io/): links bdem_drivers of drivers/",
        "target bdem_core_tests (tests/core/): links bdem_io of io/; tests/core/ may link only targets of core",
        "target bdem_core_tests (tests/core/): links bdem_tests of tests/",
        "target bdem_parallel (parallel/): links Boost::boost, a library this check does not know",
    ]
    absent = ["io/i.hpp:3:", "benchmarks/b.cpp:1:", "benchmarks/b.cpp:3:", "tests/t.cpp", "core/a.hpp",
              "drivers/d.hpp", "tests/core/c.cpp", "tests/u.cpp:1:", "tests/u.cpp:2:", "tests/u.cpp:4:",
              "tests/support.hpp", "target bdem_drivers", "target bdem_tests", "target bdem_io (io/): exports"]
    graph = ("bdem_core\tcore\tlink\tMPI::MPI_CXX;Eigen3::Eigen\n"
             "bdem_core\tcore\tinterface\tEigen3::Eigen\n"
             "bdem_parallel\tparallel\tlink\tbdem_core;MPI::MPI_CXX;METIS::METIS;Boost::boost\n"
             "bdem_parallel\tparallel\tinterface\tbdem_core;MPI::MPI_CXX;METIS::METIS\n"
             "bdem_io\tio\tlink\tbdem_core;bdem_drivers;HDF5::HDF5;toml11::toml11\n"
             "bdem_io\tio\tinterface\tbdem_core;HDF5::HDF5;$<LINK_ONLY:toml11::toml11>\n"
             "bdem_drivers\tdrivers\tlink\tbdem_io;fmt::fmt;nlohmann_json::nlohmann_json\n"
             "bdem_core_tests\ttests/core\tlink\tbdem_core;bdem_io;bdem_tests;Catch2::Catch2;Eigen3::Eigen\n"
             "bdem_core_tests\ttests/core\tsources\ttests/core/c.cpp;tests/u.cpp\n"
             "bdem_tests\ttests\tlink\tbdem_drivers;Catch2::Catch2\n"
             "bdem_tests\ttests\tsources\ttests/t.cpp\n")
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        for rel, text in files.items():
            os.makedirs(os.path.join(tmp, os.path.dirname(rel)), exist_ok=True)
            with open(os.path.join(tmp, rel), "w") as f:
                f.write(text)
        with open(os.path.join(tmp, "graph.tsv"), "w") as f:
            f.write(graph)
        problem = Problems(quiet=True)
        check(tmp, os.path.join(tmp, "graph.tsv"), problem)
        for e in expected:
            if not any(line.startswith(e) for line in problem.lines):
                failures.append(f"not reported: {e}")
        for a in absent:
            for line in problem.lines:
                if line.startswith(a):
                    failures.append(f"reported, but allowed: {line}")
        if len(problem.lines) != len(expected):
            failures.append(f"{len(problem.lines)} violations reported, {len(expected)} made")
        for line in problem.lines:
            print("  reported:", line)
    for f in failures:
        print("FAIL", f)
    print("self-test:", "ok" if not failures else f"{len(failures)} failures")
    return 1 if failures else 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) not in (2, 3) or argv[1].startswith("-"):
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    return run(argv[1], argv[2] if len(argv) == 3 else None)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
