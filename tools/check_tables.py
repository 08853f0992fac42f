#!/usr/bin/env python3
"""Reads every CSV under the given folders (default: results/) with pandas and
polars defaults and checks the intended types: a column whose name carries a
float unit (_in, _in2, _deg, _ms) or is a rate, NEES or efficiency is a float
column, the flags (`locked_in`, `suspect`, `degenerate`, `hit`) are booleans
(pandas reads a flag with empty fields as object; its values must be bools),
and no column an integer where floats were meant.
Prints one line per file; exits 1 on the first wrong type."""
import glob, sys
import pandas as pd
import polars as pl

FLOAT_SUFFIXES = ("_in", "_in2", "_deg", "_ms")
FLOAT_NAMES = {"lock_rate", "wilson_lo", "wilson_hi", "median_evaluations", "nees", "mean_nees", "nees_band_lo",
               "nees_band_hi", "efficiency", "false_fix_rate", "false_fix_lo", "false_fix_hi", "lock_rate_lo",
               "lock_rate_hi"}
BOOL_NAMES = {"locked_in", "locked_in_first_scan", "hit", "tracked_beam", "suspect", "degenerate", "best",
              "cheapest_within_best"}

def intended(col):
    if col in BOOL_NAMES:
        return "bool"
    if col in FLOAT_NAMES or col.endswith(FLOAT_SUFFIXES):
        return "float"
    return None

bad = 0
roots = sys.argv[1:] or ["results"]
files = sorted(f for r in roots for f in glob.glob(f"{r}/**/*.csv", recursive=True))
for f in files:
    p, q = pd.read_csv(f), pl.read_csv(f)
    for col in p.columns:
        want = intended(col)
        if want is None or p[col].isna().all():
            continue
        pd_kind = "float" if pd.api.types.is_float_dtype(p[col]) else "bool" if pd.api.types.is_bool_dtype(p[col]) else str(p[col].dtype)
        # A flag with missing values (an empty field where the estimator cannot
        # tell): pandas has no nullable bool by default and reads it as object
        # holding True, False and NaN; polars reads it as a nullable Boolean.
        if want == "bool" and pd_kind == "object" and p[col].dropna().map(lambda v: isinstance(v, bool)).all():
            pd_kind = "bool"
        pl_kind = "float" if q[col].dtype.is_float() else "bool" if q[col].dtype == pl.Boolean else str(q[col].dtype)
        if pd_kind != want or pl_kind != want:
            print(f"{f}: column {col}: pandas {pd_kind}, polars {pl_kind}, want {want}")
            bad += 1
    print(f"ok {f} ({len(p)} rows)")
sys.exit(1 if bad else 0)
