#!/usr/bin/env python3
"""Counts the public surface of the library crates from their rustdoc output: the items a user
can name (modules, types, traits, functions, constants, macros, as listed in each crate's
`all.html`), the inherent methods of those types and their public fields. Trait
implementations (Clone, Display, ...) are not counted.

    cargo doc --no-deps --workspace && python3 scripts/public_surface.py [DOC_DIR]

DOC_DIR defaults to target/doc.
"""
import os
import re
import sys

CRATES = ["funnel_core", "funnel_sos", "funnel_synth", "funnel_rrt"]


def count(doc, crate):
    root = os.path.join(doc, crate)
    with open(os.path.join(root, "all.html"), encoding="utf-8") as f:
        items = len(re.findall(r'<li><a href="[^"]*"', f.read()))
    modules = methods = fields = 0
    for dirpath, _, files in os.walk(root):
        for name in files:
            if name == "index.html" and dirpath != root:
                modules += 1
            if not re.match(r"(struct|enum|trait|union)\.", name):
                continue
            with open(os.path.join(dirpath, name), encoding="utf-8") as f:
                page = f.read()
            inherent = page.split('id="trait-implementations"')[0]
            methods += len(re.findall(r'<section id="method\.', inherent))
            fields += len(re.findall(r'id="structfield\.', page)) + len(re.findall(r'id="variant\.[^"]*\.field\.', page))
    return items + modules, methods, fields


def main():
    doc = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "target", "doc")
    total = [0, 0, 0]
    print(f"{'crate':<14}{'items':>7}{'methods':>9}{'fields':>8}")
    for crate in CRATES:
        c = count(doc, crate)
        total = [a + b for a, b in zip(total, c)]
        print(f"{crate:<14}{c[0]:>7}{c[1]:>9}{c[2]:>8}")
    print(f"{'all':<14}{total[0]:>7}{total[1]:>9}{total[2]:>8}")


if __name__ == "__main__":
    main()
