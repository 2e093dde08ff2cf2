#!/usr/bin/env python
"""Two sets of the paper-claims tables side by side: how far apart are they, in the members' spread?

    python bench/paper_claims.py --out /tmp/rk4.md
    python bench/paper_claims.py --method generalized_alpha --out /tmp/alpha.md
    python bench/validation_diff.py /tmp/rk4.md /tmp/alpha.md

Each cell ``mean +- sd`` of one file is compared with the same cell of the other: cells with a
spread by ``z = |mean_a - mean_b| / sqrt(sd_a^2 + sd_b^2)`` (members' standard deviations, so
z ~ 1 is the scatter of one member), cells without one (regular responses, inputs) by their
relative difference.  Printed: the distribution of z, the cells with z > ``Z_FLAG`` with their
relative difference, and the cells whose text differs (rub classes, warnings).  The same
script on two files made by one method on two machines shows what chaos alone gives.
"""

from __future__ import annotations

import argparse
import math
import re
import sys

import numpy as np

from paper_claims import MARK

#: a cell whose means lie this many members' spreads apart is listed
Z_FLAG = 2.0
_CELL = re.compile(r"^(-?[\d.]+(?:e[-+]?\d+)?)(?: \+- ([\d.]+(?:e[-+]?\d+)?))?$")


def tables(path: str) -> dict[str, list[list[str]]]:
    """The generated tables of a validation file: title -> rows of cells (the header first)."""
    out: dict[str, list[list[str]]] = {}
    title = None
    for line in open(path).read().split(MARK)[1].splitlines():
        if line.startswith("### "):
            title = line[4:]
            out[title] = []
        elif title and line.startswith("|") and not line.startswith("|---"):
            out[title].append([cell.strip() for cell in line.strip("|").split("|")])
    return out


def cells(a: dict, b: dict):
    """(table, column, row label, cell a, cell b) of every cell both files hold."""
    for title, rows in a.items():
        header = rows[0]
        for row_a, row_b in zip(rows[1:], b.get(title, [])[1:]):
            label = " ".join(row_a[:3])
            for column, cell_a, cell_b in zip(header, row_a, row_b):
                yield title, column, label, cell_a, cell_b


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a")
    parser.add_argument("b")
    args = parser.parse_args()
    z, relative, flagged, text = [], [], [], []
    for title, column, label, cell_a, cell_b in cells(tables(args.a), tables(args.b)):
        match_a, match_b = _CELL.match(cell_a), _CELL.match(cell_b)
        if not (match_a and match_b):
            if cell_a != cell_b:
                text.append((title, column, label, cell_a, cell_b))
            continue
        mean_a, mean_b = float(match_a.group(1)), float(match_b.group(1))
        spread = math.hypot(float(match_a.group(2) or 0.0), float(match_b.group(2) or 0.0))
        rel = abs(mean_a - mean_b) / max(abs(mean_a), abs(mean_b), 1e-300)
        if spread > 0.0:
            z.append(abs(mean_a - mean_b) / spread)
            if z[-1] > Z_FLAG:
                flagged.append((title, column, label, cell_a, cell_b, rel))
        else:
            relative.append(rel)
    z_values, rel_values = np.array(z), np.array(relative)
    print(f"{len(z)} cells with a spread: z median {np.median(z_values):.2f}, 90th percentile "
          f"{np.percentile(z_values, 90):.2f}, above {Z_FLAG}: {np.mean(z_values > Z_FLAG):.1%}, largest {z_values.max():.3g}")
    print(f"{len(relative)} cells without a spread: relative difference median {np.median(rel_values):.2e}, "
          f"largest {rel_values.max():.2e}")
    print(f"cells more than {Z_FLAG} spreads apart (table | column | row | a | b | relative difference):")
    for title, column, label, cell_a, cell_b, rel in flagged:
        print(f"  {title[:32]} | {column} | {label} | {cell_a} | {cell_b} | {rel:.2e}")
    print("cells whose text differs (classes, warnings, counts):")
    for title, column, label, cell_a, cell_b in text:
        print(f"  {title[:32]} | {column} | {label} | {cell_a} | {cell_b}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
