"""scripts/import_cycles.py: the check in the test command that no crate's files import each
other in a circle. It must pass on this checkout and fail on a tree that has a cycle, naming
the files and the edges that close it.
"""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "import_cycles.py"


def run(root):
    return subprocess.run([sys.executable, str(SCRIPT), str(root)], capture_output=True, text=True, timeout=120)


def write(root, rel, text):
    path = root / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_the_workspace_has_no_import_cycle():
    r = run(ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip().endswith("files") and r.stdout.startswith("0 import cycles"), r.stdout


def small_crate(tmp_path):
    write(tmp_path, "crates/demo/src/lib.rs", "mod a;\nmod b;\nmod c;\n")
    write(tmp_path, "crates/demo/src/a.rs", "use crate::b::B;\npub struct A(pub B);\n")
    write(tmp_path, "crates/demo/src/b.rs", "pub struct B;\n")
    write(tmp_path, "crates/demo/src/c.rs", "pub fn c() -> crate::a::A { crate::a::A(crate::b::B) }\n")


def test_a_tree_without_cycles_passes(tmp_path):
    small_crate(tmp_path)
    r = run(tmp_path)
    assert r.returncode == 0, r.stdout
    assert r.stdout.startswith("0 import cycles in 4 files"), r.stdout


def test_an_introduced_cycle_fails_and_is_named(tmp_path):
    small_crate(tmp_path)
    # b now names a, inline: a -> b -> a.
    write(tmp_path, "crates/demo/src/b.rs", "pub struct B;\npub fn back() -> usize { crate::a::SIZE }\n")
    r = run(tmp_path)
    assert r.returncode == 1, r.stdout
    assert "cycle in demo: crates/demo/src/a.rs, crates/demo/src/b.rs" in r.stdout, r.stdout
    assert "crates/demo/src/b.rs -> crates/demo/src/a.rs" in r.stdout, r.stdout
    assert "1 import cycles" in r.stdout


def test_a_cycle_through_super_in_a_folder_fails(tmp_path):
    write(tmp_path, "src/main.rs", "mod plan;\n")
    write(tmp_path, "src/plan/mod.rs", "mod rrt;\nmod shortcut;\n")
    write(tmp_path, "src/plan/rrt.rs", "use super::shortcut::shorten;\npub fn grow() {}\n")
    write(tmp_path, "src/plan/shortcut.rs", "use super::rrt::{grow};\npub fn shorten() { grow() }\n")
    r = run(tmp_path)
    assert r.returncode == 1, r.stdout
    assert "cycle in funnelgen: src/plan/rrt.rs, src/plan/shortcut.rs" in r.stdout, r.stdout


def test_unit_test_modules_and_comments_are_not_imports(tmp_path):
    small_crate(tmp_path)
    write(
        tmp_path,
        "crates/demo/src/b.rs",
        "pub struct B;\n// crate::a::A is built from this\n"
        '#[cfg(test)]\nmod tests {\n    use crate::a::A;\n    #[test]\n    fn t() { let _ = A(super::B); }\n}\n',
    )
    r = run(tmp_path)
    assert r.returncode == 0, r.stdout
