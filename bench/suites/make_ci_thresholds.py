#!/usr/bin/env python3
"""Writes bench/suites/ci_thresholds.yaml for bench_regression_test (docs/bench.md "CI").

    python3 bench/suites/make_ci_thresholds.py FULL_DIR CI_DIR > bench/suites/ci_thresholds.yaml

FULL_DIR: the output of `tofpipe bench --suite bench/suites/full.yaml`; CI_DIR: of the CI suite
(bench/suites/ci.yaml), only to know which configurations CI runs. Every threshold is the FULL
run's value of the same configuration plus a margin (accuracy only, never timings):
  max_all_mae_m, max_all_median_m      1.5 x measured + 2 mm
  min_all_within_5cm, min_valid_fraction   measured - 0.1
  max_cdf_error                        1.5 x measured + 0.02
  stability min_success_rate(_both)    measured - 0.1 (omitted when that is <= 0)
Standard library only.
"""
import csv
import subprocess
import sys
from pathlib import Path


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def key(r):
    return (r["scene"], r["method"], r["m"], round(float(r["base_frequency_hz"])), r["snr_level"])


def skey(r):
    return (r["map"], r["method"], r["m"], float(r["separation_m"]), float(r["snr"]),
            float(r["relative_strength"]))


def g(x):
    return f"{x:.4g}"


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    full, ci = Path(sys.argv[1]), Path(sys.argv[2])
    full_results = {key(r): r for r in rows(full / "results.csv")}
    full_stability = {skey(r): r for r in rows(full / "stability.csv")}
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=False).stdout.strip()
    except OSError:
        commit = "unknown"
    out = ["# Accuracy thresholds of bench_regression_test: the full run's values of the CI",
           "# configurations plus a margin (bench/suites/make_ci_thresholds.py; docs/bench.md).",
           f"# Generated from {full.name} at commit {commit}. Never timings.",
           "results:"]
    for r in rows(ci / "results.csv"):
        f = full_results.get(key(r))
        if f is None:
            sys.exit(f"make_ci_thresholds: CI configuration {key(r)} is not in {full}/results.csv")
        valid = float(f["valid_fraction"])
        limits = []
        if valid > 0:
            limits.append(f"max_all_mae_m: {g(1.5 * float(f['all_mae_m']) + 0.002)}")
            limits.append(f"max_all_median_m: {g(1.5 * float(f['all_median_m']) + 0.002)}")
            if float(f["all_within_5cm"]) - 0.1 > 0:
                limits.append(f"min_all_within_5cm: {g(float(f['all_within_5cm']) - 0.1)}")
            if valid - 0.1 > 0:
                limits.append(f"min_valid_fraction: {g(valid - 0.1)}")
        if f["cdf_error"]:
            limits.append(f"max_cdf_error: {g(1.5 * float(f['cdf_error']) + 0.02)}")
        if not limits:
            continue
        out.append(f"  - {{scene: {f['scene']}, method: {f['method']}, m: {f['m']}, "
                   f"base_frequency_hz: {f['base_frequency_hz']}, snr_level: {f['snr_level']}, "
                   + ", ".join(limits) + "}")
    out.append("stability:")
    for r in rows(ci / "stability.csv"):
        f = full_stability.get(skey(r))
        if f is None:
            sys.exit(f"make_ci_thresholds: CI stability cell {skey(r)} is not in {full}/stability.csv")
        limits = []
        for field in ("success_rate", "success_rate_both"):
            if f[field] and float(f[field]) - 0.1 > 0:
                limits.append(f"min_{field}: {g(float(f[field]) - 0.1)}")
        if limits:
            out.append(f"  - {{map: {f['map']}, method: {f['method']}, m: {f['m']}, "
                       f"separation_m: {f['separation_m']}, snr: {f['snr']}, "
                       f"relative_strength: {f['relative_strength']}, " + ", ".join(limits) + "}")
    print("\n".join(out))


if __name__ == "__main__":
    main()
