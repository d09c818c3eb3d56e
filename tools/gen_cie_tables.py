#!/usr/bin/env python3
"""Regenerate core/cie_tables.cpp from data/cie/*.csv (run from the repository root)."""
import csv
def table(path):
    return list(csv.reader(l for l in open(path) if not l.startswith('#')))[1:]
r = table('data/cie/cie1931_2deg_5nm.csv'); d = table('data/cie/cie_d65_10nm.csv')
col = lambda t, i: ",".join(x[i] for x in t)
out = ["// Generated from data/cie/*.csv (CIE 1931 2-degree CMFs at 5 nm; CIE D65 at 10 nm, 380-780 nm).",
       "// Do not edit by hand: regenerate with tools/gen_cie_tables.py.",
       '#include "core/cie_tables.h"', "namespace smokevis::cie {",
       f"const int kCmfCount = {len(r)};",
       f"const double kCmfNm[] = {{{col(r,0)}}};", f"const double kCmfX[] = {{{col(r,1)}}};",
       f"const double kCmfY[] = {{{col(r,2)}}};", f"const double kCmfZ[] = {{{col(r,3)}}};",
       f"const int kD65Count = {len(d)};",
       f"const double kD65Nm[] = {{{col(d,0)}}};", f"const double kD65[] = {{{col(d,1)}}};",
       "}  // namespace smokevis::cie", ""]
open('core/cie_tables.cpp', 'w').write("\n".join(out))
