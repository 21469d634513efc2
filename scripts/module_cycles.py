#!/usr/bin/env python3
"""List the pairs of modules that import each other, in every crate of the workspace.

Issue 22 asks that no two modules of any crate import each other. A module "imports" another
when its non-test code names it through a `crate::` or `super::` path (in a `use` tree or
inline). A parent and its own child are not a pair: the parent declares the child, and the
child may use what the parent holds. Test code (`#[cfg(test)] mod ...`) is left out.

Usage: python3 scripts/module_cycles.py            exit 1 and list the pairs if there are any
       python3 scripts/module_cycles.py --self-test check the checker on a made-up crate
"""
import os
import re
import sys
import tempfile


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(line.split("//", 1)[0] if "//" in line else line for line in text.splitlines())


def strip_test_blocks(text):
    """Remove inline `#[cfg(test)] mod name { ... }` blocks (brace matched)."""
    out = []
    i = 0
    pat = re.compile(r"#\[cfg\(test\)\]\s*(pub(\([^)]*\))?\s+)?mod\s+\w+\s*\{")
    while True:
        m = pat.search(text, i)
        if not m:
            out.append(text[i:])
            break
        out.append(text[i : m.start()])
        depth = 1
        j = m.end()
        while j < len(text) and depth:
            if text[j] == "{":
                depth += 1
            elif text[j] == "}":
                depth -= 1
            j += 1
        i = j
    return "".join(out)


def test_modules(text):
    """Names of child modules declared `#[cfg(test)] mod name;` (files holding only tests)."""
    return set(re.findall(r"#\[cfg\(test\)\]\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;", text))


def expand_use(tree):
    """Expand a use tree such as `a::{b, c::{d, e}}` into its paths."""
    tree = re.sub(r"\s+", "", tree)
    i = tree.find("{")
    if i < 0:
        return [tree]
    prefix = tree[:i]
    body = tree[i + 1 : tree.rfind("}")]
    parts, depth, cur = [], 0, ""
    for ch in body:
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += ch == "{"
        depth -= ch == "}"
        cur += ch
    if cur:
        parts.append(cur)
    return [prefix + q for p in parts if p for q in expand_use(p)]


def crate_modules(src):
    """Map module path (tuple) -> (file path, whether it is a mod.rs/lib.rs-style directory module)."""
    mods = {}
    for root, _, files in os.walk(src):
        for f in files:
            if not f.endswith(".rs"):
                continue
            path = os.path.join(root, f)
            rel = os.path.relpath(path, src)[:-3].split(os.sep)
            if rel == ["main"] and os.path.exists(os.path.join(src, "lib.rs")):
                rel = ["<main>"]
            dir_module = rel[-1] in ("mod", "lib", "main")
            if dir_module:
                rel = rel[:-1]
            if "bin" in rel[:1]:
                continue
            mods[tuple(rel)] = (path, dir_module)
    return mods


def dependencies(mods):
    tests = set()
    for m, (path, _) in mods.items():
        for name in test_modules(open(path).read()):
            tests.add(m + (name,))
    deps = {}
    for m, (path, dir_module) in mods.items():
        if any(m[: k + 1] in tests for k in range(len(m))):
            continue
        text = strip_test_blocks(strip_comments(open(path).read()))
        # the module a `super::` path starts from: the parent of this module
        parent = m[:-1]
        paths = []
        for tree in re.findall(r"\buse\s+((?:crate|super)::[^;]*);", text):
            paths += expand_use(tree)
        text_no_use = re.sub(r"\buse\s+[^;]*;", "", text)
        paths += re.findall(r"\b((?:crate|super)(?:::\w+)+)", text_no_use)
        found = set()
        for p in paths:
            parts = p.split("::")
            if parts[0] == "crate":
                full = tuple(parts[1:])
            else:
                base = parent
                while parts and parts[0] == "super":
                    parts = parts[1:]
                    if parts and parts[0] == "super":
                        base = base[:-1]
                full = base + tuple(parts)
            for k in range(len(full), -1, -1):
                if full[:k] in mods:
                    found.add(full[:k])
                    break
        found.discard(m)
        deps[m] = found
    return deps


def pairs(src):
    mods = crate_modules(src)
    deps = dependencies(mods)
    out = []
    names = sorted(deps)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            if b in deps[a] and a in deps[b]:
                if b[: len(a)] == a or a[: len(b)] == b:
                    continue  # a parent and its own child
                out.append(("::".join(a) or "crate", "::".join(b) or "crate"))
    return out


def self_test():
    with tempfile.TemporaryDirectory() as d:
        src = os.path.join(d, "src")
        os.makedirs(os.path.join(src, "sub"))
        files = {
            "lib.rs": "pub mod a; pub mod b; pub mod c; pub mod sub;\n",
            "a.rs": "use crate::{b::X, c};\n",
            "b.rs": "pub struct X; fn f() { crate::a::g(); }\n",
            "c.rs": "// use crate::a;\n#[cfg(test)]\nmod tests { use crate::a; }\n",
            "sub/mod.rs": "pub mod p; pub mod q; use self::p::Y;\n",
            "sub/p.rs": "pub struct Y; use super::q::Z;\n",
            "sub/q.rs": "pub struct Z; use super::{super::c, p};\n",
        }
        for name, text in files.items():
            with open(os.path.join(src, name), "w") as f:
                f.write(text)
        got = pairs(src)
        want = [("a", "b"), ("sub::p", "sub::q")]
        if got != want:
            print(f"self-test failed: got {got}, want {want}")
            return 1
    print("self-test passed: a use tree, an inline path and super:: paths are followed; comments and tests are not")
    return 0


def main():
    if "--self-test" in sys.argv[1:]:
        return self_test()
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates")
    found = []
    for crate in sorted(os.listdir(root)):
        src = os.path.join(root, crate, "src")
        if os.path.isdir(src):
            found += [(crate, a, b) for a, b in pairs(src)]
    for crate, a, b in found:
        print(f"{crate}: {a} <-> {b}")
    if found:
        print(f"{len(found)} pairs of modules import each other")
        return 1
    print("no two modules of any crate import each other")
    return 0


if __name__ == "__main__":
    sys.exit(main())
