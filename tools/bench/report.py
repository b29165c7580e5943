#!/usr/bin/env python3
"""docs/RESULTS.md from a `tofpipe bench` run.

Usage: report.py DIR --out docs/RESULTS.md [--charts-dir docs/results] [--command "..."]

Copies DIR/charts/*.png|svg (charts.py makes them first if DIR/charts/captions.json is absent)
into the charts folder (default: `results/` next to --out) and writes the Markdown: provenance,
a summary per scene (best method per metric, adaptive against the best), the full tables, the
adaptive model choice, the stability findings and every chart with a caption saying what to
read from it. Errors are in cm in the tables (the files hold metres). Exit codes as charts.py.
"""

import argparse
import json
import os
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import interpreter  # noqa: E402  (must run before numpy/matplotlib are imported)

if __name__ == "__main__":
    interpreter.require_numpy_matplotlib()

import bench_io  # noqa: E402
import charts as charts_mod  # noqa: E402
from bench_io import BenchDataError  # noqa: E402

CHART_PREFIXES = (
    "pareto_",
    "error_vs_snr_",
    "error_vs_m_",
    "error_cdf_",
    "stability_",
    "sparse_vs_diffuse",
    "choice_",
)
# Success threshold of the stability findings: "resolves" = first return within 1 cm this often.
RESOLVE_RATE = 0.9


# --- number formatting ------------------------------------------------------------------------


def cm(v):
    return "–" if v is None else f"{v * 100:.3g}"


def pct(v):
    return "–" if v is None else f"{v * 100:.1f}"


def num(v, digits=3):
    return "–" if v is None else f"{v:.{digits}g}"


def rate(v):
    if v is None:
        return "–"
    for scale, unit in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if v >= scale:
            return f"{v / scale:.3g} {unit}"
    return f"{v:.3g}"


def snr_text(level):
    return "scene" if level == "scene" else f"{level:g}"


def mhz(hz):
    return f"{hz / 1e6:g}"


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def _sort_key(r):
    order = bench_io.METHOD_ORDER
    mi = order.index(r["method"]) if r["method"] in order else len(order)
    snr = r["snr_level"]
    return (
        mi,
        r["method"],
        r["m"],
        r["base_frequency_hz"],
        snr == "scene",
        0 if snr == "scene" else snr,
    )


# --- sections ---------------------------------------------------------------------------------


def provenance(run, command):
    meta = run.meta
    get = lambda k: meta.get(k, "–") if meta.get(k) not in (None, "") else "–"  # noqa: E731
    n_methods = len({r["method"] for r in run.results})
    machine = f"{get('host')}: {get('cpu_model')}, {get('cores')} cores"
    rows = [
        ("suite", f"`{get('suite')}`"),
        ("date (UTC)", get("date")),
        ("git commit", f"`{get('git_commit')}`"),
        ("machine", machine),
        ("threads for 'all cores'", get("threads_all")),
        ("build type", get("build_type")),
        ("wall time [s]", num(meta.get("wall_s"), 4) if "wall_s" in meta else "–"),
        ("CPU time [s]", num(meta.get("cpu_s"), 4) if "cpu_s" in meta else "–"),
        (
            "configurations",
            f"{len(run.results)} ({len(run.scenes())} scenes, {n_methods} methods, "
            f"m ∈ {{{', '.join(str(m) for m in sorted({r['m'] for r in run.results}))}}})",
        ),
    ]
    return "## Provenance\n\n" + table(["", ""], rows) + f"\n\nRegenerate: `{command}`.\n"


GLOSSARY = """## What the numbers mean

All accuracy figures are over the *valid* pixels of a configuration (the others are flagged with
a reason and counted in `valid %`); *multipath* is the subset of pixels whose ground truth has more
than one return. MAE, median and RMSE are of |range error| in **cm**; `≤1 cm`, `≤2 cm`, `≤5 cm` are
the share of pixels within that error and `>10 cm` the outlier share, in **%**. `cdf error` is the
mean over pixels of max_φ |H_est(φ) − H_true(φ)| / b₀, the Kolmogorov distance of the normalised
cumulative transient density (seed 000, Figs. 9 and 11) — only for the transient methods. `CRLB`
is the Cramér–Rao bound on single-return range std at the measured SNR (formula in
docs/bench.md). Speed: `ns/px` and `px/s` on one thread (`1t`) and on all cores (`all`).
Formulas and the sim's noise model: docs/bench.md.
"""


def _best(rows, key, lower_is_better=True):
    # Only configurations with valid pixels compete: flagging everything is neither fast nor exact.
    rows = [r for r in rows if r[key] is not None and r["all_mae_m"] is not None]
    if not rows:
        return None
    sign = 1 if lower_is_better else -1
    return min(rows, key=lambda r: (sign * r[key], r["m"]))


SUMMARY_METRICS = [
    # key, label, lower is better, formatter
    ("all_mae_m", "MAE, all pixels [cm]", True, cm),
    ("all_rmse_m", "RMSE, all pixels [cm]", True, cm),
    ("all_within_1cm", "within 1 cm, all pixels [%]", False, pct),
    ("all_outlier_10cm", "outliers > 10 cm, all pixels [%]", True, pct),
    ("mp_mae_m", "MAE, multipath pixels [cm]", True, cm),
    ("mp_within_1cm", "within 1 cm, multipath pixels [%]", False, pct),
    ("cdf_error", "cumulative-density error", True, num),
    ("pixels_per_s_all", "throughput, all cores [px/s]", False, rate),
]


def scene_summary(run, scene):
    scene_rows = run.rows(scene=scene)
    schedule = charts_mod.frequency_schedule(scene_rows)
    rows = charts_mod.on_schedule(scene_rows, schedule)
    snr = charts_mod.reference_snr(rows)
    rows = [r for r in rows if r["snr_level"] == snr]
    adaptive = [r for r in rows if r["method"] == "adaptive"]
    out = []
    for key, label, lower, fmt in SUMMARY_METRICS:
        best = _best(rows, key, lower)
        if best is None:
            continue
        own = _best(adaptive, key, lower)
        if own is None:
            own_text, ratio = "–", "–"
        else:
            own_text = f"{fmt(own[key])} (m={own['m']})"
            if best[key] > 0:
                ratio = f"{own[key] / best[key]:.2f}"
            else:
                ratio = "1.00" if own[key] == 0 else "–"  # best is 0: a ratio says nothing
        out.append((label, f"{best['method']} m={best['m']}", fmt(best[key]), own_text, ratio))
    head = (
        f"### {scene} ({run.scene_kind(scene)})\n\n"
        f"At {charts_mod.fmt_schedule(schedule, [r['m'] for r in rows])}, "
        f"{charts_mod.fmt_snr(snr)}; each method at its best m for each metric.\n\n"
    )
    return head + table(["metric", "best", "value", "adaptive", "adaptive / best"], out) + "\n"


def accuracy_table(rows):
    header = [
        "method", "m", "f [MHz]", "SNR", "SNR meas.", "valid %",
        "MAE", "median", "RMSE", "≤1 cm", "≤2 cm", "≤5 cm", ">10 cm",
        "mp px", "mp MAE", "mp median", "mp RMSE", "mp ≤1 cm", "mp ≤2 cm", "mp ≤5 cm", "mp >10 cm",
    ]  # fmt: skip
    body = [
        [
            r["method"],
            r["m"],
            mhz(r["base_frequency_hz"]),
            snr_text(r["snr_level"]),
            num(r["snr_measured"]),
            pct(r["valid_fraction"]),
            cm(r["all_mae_m"]),
            cm(r["all_median_m"]),
            cm(r["all_rmse_m"]),
            pct(r["all_within_1cm"]),
            pct(r["all_within_2cm"]),
            pct(r["all_within_5cm"]),
            pct(r["all_outlier_10cm"]),
            "–" if r["mp_pixels"] is None else r["mp_pixels"],
            cm(r["mp_mae_m"]),
            cm(r["mp_median_m"]),
            cm(r["mp_rmse_m"]),
            pct(r["mp_within_1cm"]),
            pct(r["mp_within_2cm"]),
            pct(r["mp_within_5cm"]),
            pct(r["mp_outlier_10cm"]),
        ]  # fmt: skip
        for r in sorted(rows, key=_sort_key)
    ]
    return table(header, body)


def speed_table(rows):
    header = [
        "method", "m", "f [MHz]", "SNR", "cdf error", "CRLB [cm]",
        "ns/px 1t", "px/s 1t", "ns/px all", "px/s all", "threads",
    ]  # fmt: skip
    body = [
        [
            r["method"],
            r["m"],
            mhz(r["base_frequency_hz"]),
            snr_text(r["snr_level"]),
            num(r["cdf_error"]),
            cm(r["crlb_range_m"]),
            num(r["ns_per_pixel_1t"]),
            rate(r["pixels_per_s_1t"]),
            num(r["ns_per_pixel_all"]),
            rate(r["pixels_per_s_all"]),
            "–" if r["threads_all"] is None else r["threads_all"],
        ]  # fmt: skip
        for r in sorted(rows, key=_sort_key)
    ]
    return table(header, body)


def full_tables(run):
    parts = ["## Full tables\n"]
    for scene in run.scenes():
        rows = run.rows(scene=scene)
        parts.append(
            f"<details><summary>{scene} ({run.scene_kind(scene)}): {len(rows)} configurations "
            "</summary>\n\n"
            f"**Accuracy** (errors in cm, shares in %)\n\n{accuracy_table(rows)}\n\n"
            f"**Density error, bound and speed**\n\n{speed_table(rows)}\n\n</details>\n"
        )
    return "\n".join(parts)


def choice_section(run):
    rows = [r for r in run.results if r["method"] == "adaptive" and r["choice_single"] is not None]
    if not rows:
        return ""
    body = [
        [
            r["scene"],
            run.scene_kind(r["scene"]),
            r["m"],
            mhz(r["base_frequency_hz"]),
            snr_text(r["snr_level"]),
            pct(r["choice_single"]),
            pct(r["choice_sparse"]),
            pct(r["choice_diffuse"]),
            pct(r["choice_flagged"]),
        ]  # fmt: skip
        for r in sorted(rows, key=lambda r: (r["scene"],) + _sort_key(r))
    ]
    header = ["scene", "kind", "m", "f [MHz]", "SNR", "single %", "sparse (Pisarenko) %",
              "diffuse (MESE) %", "flagged %"]  # fmt: skip
    return (
        "## Adaptive model choice\n\nShare of pixels for which the adaptive method chose each "
        'model ("model no more than a scene needs": a sparse scene should be mostly single/sparse, '
        "a diffuse one mostly diffuse).\n\n" + table(header, body) + "\n"
    )


def stability_section(run):
    if not run.stability:
        return ""
    parts = [
        "## Stability findings\n\n"
        "Synthetic two-Dirac pixels through the sensor model; a trial succeeds when the first "
        "return's range is within 1 cm. The entries are the *resolution limit*: the smallest "
        f"separation [cm] from which the success rate is ≥ {RESOLVE_RATE:.0%} at every larger "
        "separation of the grid (`never` = not reached; `mean` = mean success over the map).\n"
    ]
    for map_name, ylabel, zlabel in (
        ("separation_snr", "SNR", "a2/a1"),
        ("strength_separation", "a2/a1", "SNR"),
    ):
        panels = charts_mod.stability_panels(run.stability, map_name)
        if not panels:
            continue
        ys = sorted({y for p in panels for y in p[5]})
        header = ["method", "m", "f [MHz]", zlabel] + [f"{ylabel} {y:g}" for y in ys] + ["mean"]
        body = []
        for method, m, f, z, xs, yvals, grid in panels:
            cells = []
            for y in ys:
                if y not in yvals:
                    cells.append("–")
                    continue
                success = list(grid[yvals.index(y)])
                pairs = [(x, s) for x, s in zip(xs, success) if s == s]  # drop NaN gaps
                limit = charts_mod.resolution_limit(
                    [p[0] for p in pairs], [p[1] for p in pairs], RESOLVE_RATE
                )
                cells.append("never" if limit is None else f"{limit * 100:.3g}")
            finite = grid[grid == grid]
            mean = f"{finite.mean():.2f}" if finite.size else "–"
            body.append([method, m, mhz(f), f"{z:g}"] + cells + [mean])
        body_findings = _stability_findings(panels, ylabel)
        title = (
            "separation × SNR (limit per SNR)"
            if map_name == "separation_snr"
            else "relative strength × separation (limit per a2/a1)"
        )
        parts.append(f"### {title}\n\n{body_findings}" + table(header, body) + "\n")
    return "\n".join(parts)


def _stability_findings(panels, ylabel):
    """Bullets: the closest separation any method resolves (and where), the best mean success,
    the methods that never reach RESOLVE_RATE anywhere on the map."""
    limits, means, never = [], [], []
    for method, m, f, z, xs, yvals, grid in panels:
        name = f"{method} (m={m})"
        reached = False
        for y, success in zip(yvals, grid):
            pairs = [(x, s) for x, s in zip(xs, success) if s == s]  # drop NaN gaps
            limit = charts_mod.resolution_limit(
                [p[0] for p in pairs], [p[1] for p in pairs], RESOLVE_RATE
            )
            if limit is not None:
                limits.append((limit, name, y))
                reached = True
        finite = grid[grid == grid]
        if finite.size:
            means.append((float(finite.mean()), name))
        if not reached:
            never.append(name)
    lines = []
    if limits:
        best = min(lim for lim, _, _ in limits)
        where = {}
        for lim, name, y in limits:
            if lim == best:
                where.setdefault(name, []).append(f"{y:g}")
        at = "; ".join(f"{n} at {ylabel} {', '.join(v)}" for n, v in where.items())
        lines.append(
            f"- Closest separation resolved (≥ {RESOLVE_RATE:.0%}): {best * 100:.3g} cm, {at}."
        )
    if means:
        top = max(means)
        lines.append(f"- Highest mean success over the map: {top[1]}, {top[0]:.2f}.")
    if never:
        lines.append(f"- Never ≥ {RESOLVE_RATE:.0%} anywhere on the map: {', '.join(never)}.")
    return "\n".join(lines) + "\n\n" if lines else ""


def _chart_order(name):
    for i, prefix in enumerate(CHART_PREFIXES):
        if name.startswith(prefix):
            return (i, name)
    return (len(CHART_PREFIXES), name)


def charts_section(captions, notes, link_dir):
    parts = ["## Charts\n\nPNG shown; each has an SVG next to it.\n"]
    for name in sorted(captions, key=_chart_order):
        png = f"{link_dir}/{name}.png" if link_dir else f"{name}.png"
        svg = png[:-4] + ".svg"
        parts.append(f"### {name}\n\n![{name}]({png})\n\n{captions[name]} ([SVG]({svg}))\n")
    if notes:
        parts.append("Charts not drawn for lack of input:\n\n" + "\n".join(f"- {n}" for n in notes))
    return "\n".join(parts) + "\n"


def render(run, captions, notes, link_dir, command):
    suite = run.meta.get("suite", "?")
    parts = [
        "# Results: accuracy against speed (`tofpipe bench`)\n",
        "> **Generated file — do not edit.** Written by `tools/bench/report.py` from the bench run "
        f"in `{os.path.basename(os.path.normpath(run.directory))}` (suite `{suite}`); regenerate "
        f"with `{command}`.\n",
        provenance(run, command),
        GLOSSARY,
        "## Summary per scene\n",
    ]
    parts += [scene_summary(run, s) for s in run.scenes()]
    parts += [
        choice_section(run),
        stability_section(run),
        charts_section(captions, notes, link_dir),
    ]
    parts.append(full_tables(run))
    return "\n".join(p for p in parts if p)


def suite_path(suite):
    """results.json names the suite ('full'); the command wants its file."""
    return suite if suite.endswith((".yaml", ".yml")) else f"bench/suites/{suite}.yaml"


def copy_charts(source, target, names):
    """Copies <name>.png/.svg into `target`, removing charts of earlier runs that are gone now."""
    os.makedirs(target, exist_ok=True)
    keep = {f"{n}.{ext}" for n in names for ext in ("png", "svg")}
    for entry in os.listdir(target):
        if (
            entry.endswith((".png", ".svg"))
            and entry.startswith(CHART_PREFIXES)
            and entry not in keep
        ):
            os.remove(os.path.join(target, entry))
    for entry in sorted(keep):
        src = os.path.join(source, entry)
        if not os.path.isfile(src):
            raise BenchDataError(f"{src}: listed in captions.json but missing (rerun charts.py)")
        shutil.copyfile(src, os.path.join(target, entry))


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dir", help="a `tofpipe bench --out` folder")
    parser.add_argument("--out", required=True, help="the Markdown file to write")
    parser.add_argument(
        "--charts-dir", help="where the charts go (default: results/ next to --out)"
    )
    parser.add_argument("--command", help="the command to cite as the generator")
    args = parser.parse_args(argv[1:])
    out_dir = os.path.dirname(os.path.abspath(args.out))
    charts_dir = args.charts_dir or os.path.join(out_dir, "results")
    try:
        run = bench_io.BenchRun(args.dir)
        index = os.path.join(args.dir, "charts", "captions.json")
        if not os.path.isfile(index):
            charts_mod.generate(args.dir)
        with open(index, encoding="utf-8") as f:
            doc = json.load(f)
        captions, notes = doc.get("charts", {}), doc.get("notes", [])
        copy_charts(os.path.join(args.dir, "charts"), charts_dir, captions)
        link_dir = os.path.relpath(os.path.abspath(charts_dir), out_dir).replace(os.sep, "/")
        suite = suite_path(run.meta.get("suite") or "full")
        command = args.command or f"tofpipe bench --suite {suite} --out DIR --report {args.out}"
        text = render(run, captions, notes, link_dir, command)
    except (BenchDataError, OSError, ValueError) as e:
        print(f"report: error: {e}", file=sys.stderr)
        return 2
    with open(args.out, "w", encoding="utf-8") as f:
        f.write(text)
    print(f"report: wrote {args.out} with {len(captions)} charts in {charts_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
