#!/usr/bin/env python3
"""The code's shape, checked: what Cargo cannot enforce by itself.

1. The crates' dependency rules (from `cargo tree`): estimation and planning
   depend on no transport, tokio or iceoryx2, nor does teamwork; the
   orchestrator does not depend on the agent, nor on the robot's MILP
   (good_lp, microlp: teamwork's `robot` feature); record depends on no crate of ours but protocol.
   transport alone reaches no tokio; with its `zenoh` feature (on in the
   binaries) Zenoh brings its own tokio runtime, but transport's code stays
   synchronous: tokio is never a direct dependency of it.
2. No source file over 500 lines, tests excepted (files named tests.rs,
   *_tests.rs, testkit.rs, and everything under a tests/ or benches/ folder).
3. No two files import each other: for every `use` of `crate::`, `super::`
   or `self::` paths (re-exports, `pub use`, excepted: they are a module's
   surface, not a dependency of its code), the file it names; a pair of
   files that name each other is an error.

Run from the repository root: `python3 scripts/check-shape.py`. Exits 1 and
says what is wrong, 0 with one summary line otherwise.
"""
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CRATES = ["protocol", "estimation", "planning", "teamwork", "transport", "record", "agent", "saboteur", "orchestrator"]
MAX_LINES = 500
# (crate, crates it must not reach, through any path of normal dependencies)
FORBIDDEN = [
    ("estimation", ["transport", "tokio", "iceoryx2", "agent", "orchestrator"]),
    ("planning", ["transport", "tokio", "iceoryx2", "agent", "orchestrator"]),
    ("protocol", ["estimation", "planning", "transport", "record", "agent", "orchestrator", "iceoryx2", "tokio"]),
    ("record", ["estimation", "planning", "transport", "agent", "orchestrator", "iceoryx2", "tokio"]),
    ("transport", ["estimation", "planning", "agent", "orchestrator", "tokio"]),
    ("teamwork", ["transport", "tokio", "iceoryx2", "agent", "orchestrator"]),
    # The orchestrator drives the simulated person (teamwork without its
    # `robot` feature); the robot's planner (the MILP and its solver) stays
    # in the agent.
    ("orchestrator", ["agent", "planning", "saboteur", "good_lp", "microlp"]),
]
# (crate, features, crates it must not depend on directly)
FORBIDDEN_DIRECT = [
    ("transport", ["zenoh"], ["tokio"]),
]


def dependencies(crate, extra=()):
    args = ["cargo", "tree", "-p", crate, "-e", "normal", "--prefix", "none", "--format", "{p}", *extra]
    out = subprocess.run(args + ["--offline"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        out = subprocess.run(args, cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"cargo tree -p {crate} failed: {out.stderr.strip()}")
    return {line.split()[0] for line in out.stdout.splitlines() if line.strip()}


def is_test_file(path):
    parts = path.parts
    return (
        "tests" in parts or "benches" in parts
        or path.name in ("tests.rs", "testkit.rs") or path.name.endswith("_tests.rs")
    )


def module_of(src, path):
    """The module path of `path` inside a crate whose root folder is `src`."""
    rel = path.relative_to(src).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] in ("lib", "main", "mod"):
        parts = parts[:-1]
    return tuple(parts)


USE = re.compile(r"^\s*use\s+((?:crate|super|self)(?:::\w+)*)(?:::\{([^;]*)\})?", re.M)


def imports(src, path, modules):
    """The files whose items `path` imports with a non-`pub` `use`."""
    here = module_of(src, path)
    # The module a `super::` in this file is relative to: a mod.rs/lib.rs is
    # its folder's module; any other file is a module of its own.
    own = here
    targets = set()
    text = path.read_text(encoding="utf-8")
    for m in USE.finditer(text):
        head = m.group(1).split("::")
        names = [n.strip().split("::")[0].split(" as ")[0] for n in (m.group(2) or "").split(",") if n.strip()]
        base = list(own)
        rest = head
        if head[0] == "crate":
            base, rest = [], head[1:]
        while rest and rest[0] in ("super", "self"):
            if rest[0] == "super":
                base = base[:-1]
            rest = rest[1:]
        candidates = [tuple(base + rest + [n]) for n in names if n not in ("self", "*")] or [tuple(base + rest)]
        if "self" in names or "*" in names:
            candidates.append(tuple(base + rest))
        for c in candidates:
            # The longest prefix that is a module with a file of its own.
            for cut in range(len(c), -1, -1):
                if c[:cut] in modules:
                    if modules[c[:cut]] != path:
                        targets.add(modules[c[:cut]])
                    break
    return targets


def main():
    problems = []
    for crate, banned in FORBIDDEN:
        deps = dependencies(crate)
        for b in banned:
            if b in deps:
                problems.append(f"{crate} depends on {b} (cargo tree -p {crate} -i {b})")
    for crate, features, banned in FORBIDDEN_DIRECT:
        extra = ["--features", ",".join(features), "--depth", "1"]
        direct = dependencies(crate, extra) - {crate}
        for b in banned:
            if b in direct:
                problems.append(f"{crate} (features {features}) depends on {b} directly")

    files = 0
    for crate in CRATES:
        src = ROOT / crate / "src"
        paths = sorted(src.rglob("*.rs"))
        for p in paths:
            files += 1
            n = sum(1 for _ in p.open(encoding="utf-8"))
            if n > MAX_LINES and not is_test_file(p.relative_to(ROOT)):
                problems.append(f"{p.relative_to(ROOT)} has {n} lines (at most {MAX_LINES} outside tests)")
        modules = {module_of(src, p): p for p in paths}
        edges = {p: imports(src, p, modules) for p in paths}
        for a, bs in edges.items():
            for b in bs:
                if a in edges.get(b, set()) and str(a) < str(b):
                    problems.append(f"{a.relative_to(ROOT)} and {b.relative_to(ROOT)} import each other")

    if problems:
        print("check-shape: " + "\n check-shape: ".join(problems))
        sys.exit(1)
    print(f"check-shape: {len(CRATES)} crates keep their dependency rules; {files} files, none over {MAX_LINES} lines outside tests, no two import each other")


if __name__ == "__main__":
    main()
