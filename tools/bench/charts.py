#!/usr/bin/env python3
"""Charts of a `tofpipe bench` run: `charts.py DIR` writes DIR/charts/*.png and *.svg.

Each chart names its scene, m, base frequency and SNR in its title, so it reads without this
code. DIR/charts/captions.json records, per chart, a one-line "what to read from it" that
report.py puts under the image. Inputs that are absent (no stability.csv, no maps/) skip their
charts with a printed note. Exit codes: 0 ok, 2 malformed input (the message names file,
line, column and value), 3 numpy/matplotlib missing.

Charts (issue 6):
  pareto_<scene>            MAE against throughput on all cores, one point per method x m,
                            the Pareto front (max throughput, min error) as a step line
  error_vs_snr_<scene>      RMSE and MAE against measured SNR per method, with the CRLB
  error_vs_m_<scene>        MAE against m per method (and base frequency)
  error_cdf_<scene>         cumulative distribution of |error| per method
  stability_separation_snr  two-return success rate (1st return within 1 cm) over separation x SNR
  stability_strength_separation   the same over relative strength x separation
  sparse_vs_diffuse         Pisarenko, MESE, adaptive side by side on sparse and diffuse scenes
  sparse_vs_diffuse_maps    their per-pixel |error| maps, where maps/ has them
  choice_<scene>_m<m>       the adaptive model-choice map with the share of each model
"""

import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import interpreter  # noqa: E402  (must run before numpy/matplotlib are imported)

if __name__ == "__main__":
    interpreter.require_numpy_matplotlib()

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import FuncFormatter, MaxNLocator, NullFormatter  # noqa: E402

import bench_io  # noqa: E402
from bench_io import BenchDataError, methods_in  # noqa: E402

# Deterministic SVG (no date, fixed ids) so regenerated docs/results/ diff only when data change.
matplotlib.rcParams["svg.hashsalt"] = "tofpipe-bench"
matplotlib.rcParams["font.size"] = 9

CM_PER_M = 100.0
SUCCESS_CRITERION = "success = first-return range error < 1 cm"
# One colour and marker per method, the same in every chart.
_PALETTE = ["#7f7f7f", "#8c564b", "#9467bd", "#1f77b4", "#d62728", "#2ca02c", "#e377c2", "#17becf"]
_MARKERS = ["v", "s", "D", "o", "^", "*", "P", "X"]
# Adaptive choice codes 0..3: flagged (dark grey), single (green), sparse (blue), diffuse (orange).
CHOICE_COLOURS = ["#404040", "#4daf4a", "#377eb8", "#ff7f00"]


def method_style(method):
    order = bench_io.METHOD_ORDER
    # Unknown methods get a fixed slot from their name (not hash(): that changes per process).
    i = order.index(method) if method in order else len(order) + sum(map(ord, method)) % 2
    return _PALETTE[i % len(_PALETTE)], _MARKERS[i % len(_MARKERS)]


def method_linewidth(method):
    # Earlier methods draw thicker, so a method that equals another (adaptive choosing MESE on
    # every pixel) shows as a thin line inside a thick one instead of hiding it.
    order = bench_io.METHOD_ORDER
    return 2.8 - 0.35 * (order.index(method) if method in order else len(order))


# --- small pure helpers (unit-tested) ------------------------------------------------------------


def pareto_front(points):
    """Indices of the Pareto-optimal points of [(throughput, error), ...], by throughput ascending.

    A point is on the front when no other point has at least its throughput and at most its
    error with one of the two strictly better. Points with None or non-finite values are
    ignored; of exact duplicates the first is kept.
    """
    valid = [
        (x, y, i)
        for i, (x, y) in enumerate(points)
        if x is not None and y is not None and math.isfinite(x) and math.isfinite(y)
    ]
    # Highest throughput first; among equal throughput the lowest error first, then input order.
    valid.sort(key=lambda p: (-p[0], p[1], p[2]))
    front, best_error = [], math.inf
    for x, y, i in valid:
        if y < best_error:
            front.append(i)
            best_error = y
    front.reverse()
    return front


def frequency_schedule(rows):
    """{m: base frequency [Hz]} that the charts show: per m the frequency with the most rows;
    ties go to the frequency with the most rows over all m (the suite's main one), then the
    lowest. A suite picks f per m (m·f within the light's modulation limit) and may add
    off-schedule frequencies for some m; those appear as extra points, not as the line."""
    counts, overall = {}, {}
    for r in rows:
        key = (r["m"], r["base_frequency_hz"])
        counts[key] = counts.get(key, 0) + 1
        overall[key[1]] = overall.get(key[1], 0) + 1
    schedule = {}
    for m in sorted({m for m, _ in counts}):
        candidates = [f for (mm, f) in counts if mm == m]
        schedule[m] = max(candidates, key=lambda f: (counts[(m, f)], overall[f], -f))
    return schedule


def on_schedule(rows, schedule):
    return [r for r in rows if schedule.get(r["m"]) == r["base_frequency_hz"]]


def fmt_schedule(schedule, ms=None):
    """'f = 23 MHz' or 'f = 23 MHz (m 2–4), 20 MHz (m 5)' for the m in `ms` (default: all)."""
    ms = sorted(schedule if ms is None else set(ms) & set(schedule))
    groups = []  # [f, first m, last m] runs of consecutive m with one frequency
    for m in ms:
        if groups and groups[-1][0] == schedule[m]:
            groups[-1][2] = m
        else:
            groups.append([schedule[m], m, m])
    if len(groups) == 1:
        return fmt_frequency(groups[0][0])
    parts = [f"{f / 1e6:g} MHz (m {a}{'' if a == b else f'–{b}'})" for f, a, b in groups]
    return "f = " + ", ".join(parts)


def reference_snr(rows):
    """The scene's own exposure ("scene") if run, else the median nominal SNR level."""
    levels = {r["snr_level"] for r in rows}
    if "scene" in levels:
        return "scene"
    numeric = sorted(levels)
    return numeric[len(numeric) // 2] if numeric else None


def fmt_frequency(hz):
    return f"f = {hz / 1e6:g} MHz"


def fmt_snr(level):
    return "the scene's own exposure" if level == "scene" else f"nominal SNR {level:g}"


def resolution_limit(separations, success, threshold=0.9):
    """Smallest separation from which every larger one in the grid reaches `threshold`; or None."""
    pairs = sorted(zip(separations, success))
    limit = None
    for s, rate in reversed(pairs):
        if rate is None or rate < threshold:
            break
        limit = s
    return limit


# --- chart writer ---------------------------------------------------------------------------------


class ChartSet:
    """Writes figures as PNG + SVG into one folder and remembers a caption for each."""

    def __init__(self, folder):
        self.folder = folder
        self.captions = {}
        self.notes = []
        os.makedirs(folder, exist_ok=True)

    def save(self, fig, name, caption, dpi=120):
        _plain_log_axes(fig)
        for ext in ("png", "svg"):
            fig.savefig(
                os.path.join(self.folder, f"{name}.{ext}"),
                dpi=dpi,
                bbox_inches="tight",
                metadata={"Date": None} if ext == "svg" else None,
            )
        plt.close(fig)
        self.captions[name] = caption

    def note(self, text):
        print(f"charts: {text}")
        self.notes.append(text)

    def write_index(self):
        with open(os.path.join(self.folder, "captions.json"), "w", encoding="utf-8") as f:
            json.dump({"charts": self.captions, "notes": self.notes}, f, indent=1, sort_keys=True)


def _cm(values):
    return [None if v is None else v * CM_PER_M for v in values]


def _maybe_log_y(ax, values):
    # Log when the errors span more than ~one decade (a 70 cm naive point would flatten the rest).
    positive = [v for v in values if v is not None and v > 0]
    if positive and max(positive) / min(positive) > 8:
        ax.set_yscale("log")


def _plain_number(v, _position=None):
    for scale, unit in ((1e9, " G"), (1e6, " M"), (1e4, " k")):
        if abs(v) >= scale:
            return f"{v / scale:g}{unit}"
    return f"{v:g}"


def _minor_number(v, _position=None):
    # Minor log ticks: label 2, 3 and 5 times a power of ten only (the others would collide).
    if v <= 0:
        return ""
    mantissa = v / 10 ** math.floor(math.log10(v) + 1e-9)
    return _plain_number(v) if min(abs(mantissa - k) for k in (2, 3, 5)) < 1e-6 else ""


def _plain_log_axes(fig):
    """Log-axis labels as plain numbers (2, 5, 10 cm; 3 M px/s; not 2×10⁰); minor ticks are
    labelled only where an axis spans under ~1.5 decades and its major ticks alone would leave
    it almost unlabelled. Runs when a figure is saved, once every limit is final."""
    plain = FuncFormatter(_plain_number)
    for ax in fig.axes:
        for axis, (lo, hi), scale in (
            (ax.xaxis, ax.get_xlim(), ax.get_xscale()),
            (ax.yaxis, ax.get_ylim(), ax.get_yscale()),
        ):
            if scale != "log":
                continue
            axis.set_major_formatter(plain)
            narrow = lo > 0 and hi / lo < 30
            axis.set_minor_formatter(FuncFormatter(_minor_number) if narrow else NullFormatter())


def _scene_label(run, scene):
    return f"{scene} ({run.scene_kind(scene)} scene)"


# --- per-scene charts -----------------------------------------------------------------------------


def chart_pareto(run, scene, charts):
    schedule = frequency_schedule(run.rows(scene=scene))
    scheduled = on_schedule(run.rows(scene=scene), schedule)
    snr = reference_snr(scheduled)
    rows = [
        r
        for r in scheduled
        if r["snr_level"] == snr
        and r["pixels_per_s_all"] is not None
        and r["all_mae_m"] is not None
    ]
    if not rows:
        charts.note(f"pareto_{scene}: skipped, no row with both pixels_per_s_all and all_mae_m")
        return
    threads = max((r["threads_all"] or 0) for r in rows) or None
    fig, ax = plt.subplots(figsize=(8, 5.5))
    handles = []
    for method in methods_in(rows):
        colour, marker = method_style(method)
        mine = sorted((r for r in rows if r["method"] == method), key=lambda r: r["m"])
        x = [r["pixels_per_s_all"] for r in mine]
        y = [r["all_mae_m"] * CM_PER_M for r in mine]
        ax.scatter(x, y, color=colour, marker=marker, s=36, zorder=3)
        ax.plot(x, y, color=colour, lw=0.8, alpha=0.35, zorder=1)  # this method's points in m order
        for r, xi, yi in zip(mine, x, y):
            # A low valid share makes a low MAE cheap: say so next to the point.
            valid = r["valid_fraction"]
            label = f"m={r['m']}" + (
                f" ({valid:.0%} valid)" if valid is not None and valid < 0.9 else ""
            )
            ax.annotate(label, (xi, yi), textcoords="offset points", xytext=(4, 3), fontsize=7)
        mp = [(r["pixels_per_s_all"], r["mp_mae_m"]) for r in mine if r["mp_mae_m"] is not None]
        if mp:
            ax.scatter(
                [p[0] for p in mp],
                [p[1] * CM_PER_M for p in mp],
                facecolors="none",
                edgecolors=colour,
                marker=marker,
                s=36,
                zorder=3,
            )
        handles.append(Line2D([], [], color=colour, marker=marker, ls="", label=method))
    front = pareto_front([(r["pixels_per_s_all"], r["all_mae_m"]) for r in rows])
    fx = [rows[i]["pixels_per_s_all"] for i in front]
    fy = [rows[i]["all_mae_m"] * CM_PER_M for i in front]
    ax.plot(fx, fy, drawstyle="steps-pre", color="black", lw=1.5, alpha=0.7, zorder=2)
    ax.scatter(fx, fy, s=130, facecolors="none", edgecolors="black", lw=1.2, zorder=4)
    handles.append(Line2D([], [], color="black", lw=1.5, label="Pareto front (all pixels)"))
    drawn = {(r["method"], r["m"]) for r in rows}
    for r in scheduled:
        if r["snr_level"] == snr and (r["method"], r["m"]) not in drawn and r["all_mae_m"] is None:
            handles.append(Line2D([], [], ls="", label=f"{r['method']} m={r['m']}: no valid pixel"))
    if any(r["mp_mae_m"] is not None for r in rows):
        handles.append(
            Line2D(
                [], [], color="grey", marker="o", mfc="none", ls="", label="multipath pixels only"
            )
        )
    ax.set_xscale("log")
    _maybe_log_y(ax, [r["all_mae_m"] for r in rows] + [r["mp_mae_m"] for r in rows])
    ax.set_xlabel(
        f"throughput on all cores ({threads} thread{'s' if threads > 1 else ''}) [pixels/s]"
        if threads
        else "throughput on all cores [pixels/s]"
    )
    ax.set_ylabel("range MAE over valid pixels [cm]")
    ax.set_title(
        f"{_scene_label(run, scene)}: accuracy against throughput\n"
        f"{fmt_schedule(schedule, [r['m'] for r in rows])}, {fmt_snr(snr)}; "
        "one point per method x m (filled: all pixels)"
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(handles=handles, fontsize=8, loc="best")
    best = rows[front[0]] if front else None
    caption = (
        f"{scene}: lower is more accurate, right is faster; points on the black step line are "
        f"not beaten on both at once ({fmt_snr(snr)})."
    )
    if best:
        caption += f" The most accurate front point is {best['method']} m={best['m']}."
    charts.save(fig, f"pareto_{scene}", caption)


def chart_error_vs_snr(run, scene, charts):
    rows_scene = [
        r
        for r in run.rows(scene=scene)
        if r["snr_measured"] is not None and r["snr_measured"] > 0 and r["all_rmse_m"] is not None
    ]
    schedule = frequency_schedule(run.rows(scene=scene))
    rows = on_schedule(rows_scene, schedule)
    # A panel per m that was swept over SNR (at least two SNR levels); one point is no curve.
    ms = sorted(
        m for m in {r["m"] for r in rows} if len({r["snr_level"] for r in rows if r["m"] == m}) > 1
    )
    if not ms:
        charts.note(f"error_vs_snr_{scene}: skipped, no m with two or more SNR levels")
        return
    rows = [r for r in rows if r["m"] in ms]
    ncols = min(4, len(ms))
    nrows = math.ceil(len(ms) / ncols)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(max(8.0, 3.6 * ncols + 0.5), 3.2 * nrows + 1.2),
        squeeze=False,
        sharey=True,
    )
    methods = methods_in(rows)
    for ax, m in zip(axes.flat, ms):
        panel = [r for r in rows if r["m"] == m]
        for method in methods:
            colour, marker = method_style(method)
            mine = sorted(
                (r for r in panel if r["method"] == method), key=lambda r: r["snr_measured"]
            )
            if not mine:
                continue
            x = [r["snr_measured"] for r in mine]
            ax.plot(
                x,
                _cm([r["all_rmse_m"] for r in mine]),
                color=colour,
                marker=marker,
                ms=4,
                lw=method_linewidth(method),
            )
            mae = [(r["snr_measured"], r["all_mae_m"]) for r in mine if r["all_mae_m"] is not None]
            ax.plot([p[0] for p in mae], _cm([p[1] for p in mae]), color=colour, ls=":", lw=1)
        # The bound depends on the configuration, not the method: average over methods per level.
        by_level = {}
        for r in panel:
            if r["crlb_range_m"] is not None and r["crlb_range_m"] > 0:
                by_level.setdefault(r["snr_level"], []).append(
                    (r["snr_measured"], r["crlb_range_m"])
                )
        bound = sorted(
            (np.mean([p[0] for p in v]), np.mean([p[1] for p in v])) for v in by_level.values()
        )
        if bound:
            ax.plot(
                [b[0] for b in bound], [b[1] * CM_PER_M for b in bound], "k--", lw=1.5, zorder=5
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"m = {m}, {fmt_frequency(schedule[m])}")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_xlabel("measured SNR |b1|/σ(b1)")
    for ax in axes[:, 0]:
        ax.set_ylabel("range error [cm]")
    for ax in list(axes.flat)[len(ms) :]:
        ax.set_visible(False)
    handles = [
        Line2D([], [], color=method_style(me)[0], marker=method_style(me)[1], label=me)
        for me in methods
    ]
    handles += [
        Line2D([], [], color="grey", label="RMSE (solid)"),
        Line2D([], [], color="grey", ls=":", label="MAE (dotted)"),
        Line2D([], [], color="black", ls="--", label="Cramér–Rao bound, single return"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 5), fontsize=8)
    fig.suptitle(
        f"{_scene_label(run, scene)}: range error against measured SNR\n"
        "all valid pixels; the dashed line is the physical limit for one return"
    )
    fig.tight_layout(rect=(0, 0.1 if nrows == 1 else 0.06, 1, 1))
    charts.save(
        fig,
        f"error_vs_snr_{scene}",
        f"{scene}: how far each method's RMSE sits above the Cramér–Rao bound (dashed) as SNR "
        "grows; a line flattening above the bound is a bias floor (multipath), not noise."
        + _snr_finding(rows),
    )


def _snr_finding(rows):
    """' At SNR 180 (m=4) the lowest RMSE is mese's 1.9 cm, 25x the bound.' or ''."""
    top = max(rows, key=lambda r: r["snr_measured"])
    at_top = [
        r
        for r in rows
        if r["m"] == top["m"] and r["snr_level"] == top["snr_level"] and r["all_rmse_m"] is not None
    ]
    best = min(at_top, key=lambda r: r["all_rmse_m"])
    text = (
        f" At measured SNR {best['snr_measured']:.3g} (m={best['m']}) the lowest RMSE is "
        f"{best['method']}'s {best['all_rmse_m'] * CM_PER_M:.3g} cm"
    )
    if best["crlb_range_m"]:
        text += f", {best['all_rmse_m'] / best['crlb_range_m']:.3g}× the bound"
    return text + "."


def _within_finding(run, scene, chosen, schedule, snr):
    """' Most pixels within 1 cm: adaptive, 95.3 %.' from results.csv at the charted m, or ''."""
    rows = []
    for method, m in chosen.items():
        rows += [
            r
            for r in run.rows(scene=scene, method=method, m=m, snr_level=snr)
            if r["base_frequency_hz"] == schedule.get(m) and r["all_within_1cm"] is not None
        ]
    if not rows:
        return ""
    best = max(rows, key=lambda r: r["all_within_1cm"])
    return f" Most pixels within 1 cm: {best['method']}, {best['all_within_1cm']:.1%}."


def chart_error_vs_m(run, scene, charts):
    rows_scene = run.rows(scene=scene)
    schedule = frequency_schedule(rows_scene)
    snr = reference_snr(on_schedule(rows_scene, schedule))
    rows = [r for r in rows_scene if r["snr_level"] == snr and r["all_mae_m"] is not None]
    if len({r["m"] for r in rows}) < 2:
        charts.note(f"error_vs_m_{scene}: skipped, fewer than two m at {fmt_snr(snr)}")
        return
    has_mp = any(r["mp_mae_m"] is not None for r in rows)
    subsets = [("all_mae_m", "all valid pixels")] + (
        [("mp_mae_m", "multipath pixels")] if has_mp else []
    )
    fig, axes = plt.subplots(
        1, len(subsets), figsize=(6 * len(subsets), 4.8), squeeze=False, sharey=True
    )
    methods = methods_in(rows)
    off_schedule = False
    for ax, (key, label) in zip(axes[0], subsets):
        for method in methods:
            colour, marker = method_style(method)
            mine = [r for r in rows if r["method"] == method and r[key] is not None]
            line = sorted(on_schedule(mine, schedule), key=lambda r: r["m"])
            ax.plot(
                [r["m"] for r in line],
                _cm([r[key] for r in line]),
                color=colour,
                marker=marker,
                ms=4,
                lw=method_linewidth(method),
            )
            # Other base frequencies at the same m: hollow markers labelled with f [MHz].
            for r in mine:
                if r not in line:
                    off_schedule = True
                    ax.scatter(
                        [r["m"]], [r[key] * CM_PER_M], marker=marker, s=30, facecolors="none",
                        edgecolors=colour, zorder=3,
                    )  # fmt: skip
                    ax.annotate(
                        f"{r['base_frequency_hz'] / 1e6:g}",
                        (r["m"], r[key] * CM_PER_M),
                        textcoords="offset points",
                        xytext=(4, -2),
                        fontsize=6,
                        color=colour,
                    )
        ax.set_yscale("log")
        ax.set_xlabel("m (number of frequencies / harmonics)")
        ax.set_title(label)
        ax.grid(True, which="both", alpha=0.3)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes[0, 0].set_ylabel("range MAE [cm]")
    handles = [
        Line2D([], [], color=method_style(me)[0], marker=method_style(me)[1], label=me)
        for me in methods
    ]
    if off_schedule:
        handles.append(
            Line2D([], [], color="grey", marker="o", mfc="none", ls="",
                   label="other base frequency (label: MHz)")
        )  # fmt: skip
    axes[0, -1].legend(handles=handles, fontsize=8)
    fig.suptitle(
        f"{_scene_label(run, scene)}: range MAE against m, {fmt_snr(snr)}\n"
        f"lines: {fmt_schedule(schedule, [r['m'] for r in rows])}"
    )
    fig.tight_layout()
    charts.save(
        fig,
        f"error_vs_m_{scene}",
        f"{scene}: what each extra frequency buys; a method whose line keeps falling uses the "
        f"extra moments, a flat line gains nothing from them ({fmt_snr(snr)}).",
    )


def _best_m(run, scene, method, schedule, snr):
    rows = [
        r
        for r in on_schedule(run.rows(scene=scene, method=method, snr_level=snr), schedule)
        if r["all_mae_m"] is not None
    ]
    return min(rows, key=lambda r: (r["all_mae_m"], r["m"]))["m"] if rows else None


def chart_error_cdf(run, scene, charts):
    if run.errors is None:
        return  # noted once by the caller
    rows_scene = [e for e in run.errors if e["scene"] == scene]
    if not rows_scene:
        charts.note(f"error_cdf_{scene}: skipped, errors.csv has no rows for this scene")
        return
    schedule = frequency_schedule(run.rows(scene=scene)) or frequency_schedule(rows_scene)
    rows = on_schedule(rows_scene, schedule)
    snr = reference_snr(rows)
    rows = [e for e in rows if e["snr_level"] == snr and e["error_m"] is not None]
    if not rows:
        charts.note(f"error_cdf_{scene}: skipped, no errors.csv rows on the frequency schedule")
        return
    subsets = [s for s in ("all", "multipath") if any(e["subset"] == s for e in rows)]
    fig, axes = plt.subplots(1, len(subsets), figsize=(6 * len(subsets), 4.6), squeeze=False)
    methods = methods_in(rows)
    chosen = {}
    for method in methods:
        ms = sorted({e["m"] for e in rows if e["method"] == method})
        best = _best_m(run, scene, method, schedule, snr)
        chosen[method] = best if best in ms else ms[-1]
    floor_cm = 1e-3  # 10 µm: zero errors are drawn here on the log axis
    for ax, subset in zip(axes[0], subsets):
        for method in methods:
            colour, _ = method_style(method)
            q = sorted(
                (e["quantile"], e["error_m"])
                for e in rows
                if e["method"] == method and e["m"] == chosen[method] and e["subset"] == subset
            )
            if q:
                ax.plot(
                    [max(p[1] * CM_PER_M, floor_cm) for p in q],
                    [p[0] for p in q],
                    color=colour,
                    lw=method_linewidth(method),
                    label=f"{method} (m={chosen[method]}, "
                    f"{schedule[chosen[method]] / 1e6:g} MHz)",
                )
        for x in (1, 2, 5, 10):
            ax.axvline(x, color="grey", lw=0.6, ls=":")
        ax.set_xscale("log")
        ax.set_ylim(0, 1)
        ax.set_xlabel("|range error| [cm] (dotted: 1, 2, 5, 10 cm)")
        ax.set_ylabel("share of valid pixels with smaller error")
        ax.set_title("all valid pixels" if subset == "all" else "multipath pixels")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle(
        f"{_scene_label(run, scene)}: cumulative distribution of |range error|\n"
        f"{fmt_snr(snr)}; each method at its lowest-MAE m (legend)"
    )
    fig.tight_layout()
    charts.save(
        fig,
        f"error_cdf_{scene}",
        f"{scene}: read the share of pixels below 1/2/5 cm where each curve crosses the dotted "
        f"lines; the right tail is the outliers ({fmt_snr(snr)})."
        + _within_finding(run, scene, chosen, schedule, snr),
    )


# --- stability maps -------------------------------------------------------------------------------

_STABILITY_AXES = {
    # map: (x key, x label, y key, y label, fixed key, fixed label)
    "separation_snr": (
        "separation_m",
        "separation of the two returns [cm]",
        "snr",
        "SNR",
        "relative_strength",
        "a2/a1",
    ),
    "strength_separation": (
        "separation_m",
        "separation of the two returns [cm]",
        "relative_strength",
        "relative strength a2/a1",
        "snr",
        "SNR",
    ),
}


def _most_common(values):
    counts = {}
    for v in values:
        counts[v] = counts.get(v, 0) + 1
    return min(counts, key=lambda v: (-counts[v], v))


def stability_panels(rows, map_name):
    """[(method, m, f, fixed value, x values, y values, success grid with NaN gaps)] for one map."""
    xk, _, yk, _, zk, _ = _STABILITY_AXES[map_name]
    rows = [r for r in rows if r["map"] == map_name]
    panels = []
    for method in methods_in(rows):
        mine = [r for r in rows if r["method"] == method]
        for m, f in sorted({(r["m"], r["base_frequency_hz"]) for r in mine}):
            cell = [r for r in mine if r["m"] == m and r["base_frequency_hz"] == f]
            z = _most_common([r[zk] for r in cell])
            cell = [r for r in cell if r[zk] == z]
            xs = sorted({r[xk] for r in cell})
            ys = sorted({r[yk] for r in cell})
            grid = np.full((len(ys), len(xs)), np.nan)
            for r in cell:
                rate = r["success_rate"]
                grid[ys.index(r[yk]), xs.index(r[xk])] = np.nan if rate is None else rate
            panels.append((method, m, f, z, xs, ys, grid))
    return panels


def chart_stability(run, map_name, charts):
    panels = stability_panels(run.stability, map_name)
    if not panels:
        charts.note(f"stability_{map_name}: skipped, stability.csv has no '{map_name}' rows")
        return
    _, xlabel, _, ylabel, _, zlabel = _STABILITY_AXES[map_name]
    methods = list(dict.fromkeys(p[0] for p in panels))
    per_method = max(sum(1 for p in panels if p[0] == me) for me in methods)
    if per_method == 1:
        # One panel per method: wrap them three to a row instead of one tall column.
        ncols = min(3, len(panels))
        nrows = math.ceil(len(panels) / ncols)
        slots = [divmod(i, ncols) for i in range(len(panels))]
    else:
        # Several (m, f) per method: one row per method, one column per (m, f).
        ncols, nrows = per_method, len(methods)
        slots = []
        for ri, method in enumerate(methods):
            slots += [(ri, ci) for ci in range(sum(1 for p in panels if p[0] == method))]
    ordered = [p for me in methods for p in panels if p[0] == me]
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(3.4 * ncols + 1.2, 2.9 * nrows + 0.8),
        squeeze=False,
        layout="constrained",
    )
    for ax in axes.flat:
        ax.set_visible(False)
    image = None
    for (ri, ci), (method, m, f, z, xs, ys, grid) in zip(slots, ordered):
        ax = axes[ri, ci]
        ax.set_visible(True)
        image = ax.imshow(
            np.ma.masked_invalid(grid),
            origin="lower",
            aspect="auto",
            cmap="viridis",
            vmin=0.0,
            vmax=1.0,
            interpolation="nearest",
        )
        if grid.size <= 48:
            for (yi, xi), v in np.ndenumerate(grid):
                if not np.isnan(v):
                    ax.text(
                        xi,
                        yi,
                        f"{v:.2f}",
                        ha="center",
                        va="center",
                        fontsize=6,
                        color="white" if v < 0.6 else "black",
                    )
        step_x = max(1, len(xs) // 6)
        ax.set_xticks(range(0, len(xs), step_x))
        ax.set_xticklabels([f"{xs[i] * CM_PER_M:.3g}" for i in range(0, len(xs), step_x)])
        step_y = max(1, len(ys) // 6)
        ax.set_yticks(range(0, len(ys), step_y))
        ax.set_yticklabels([f"{ys[i]:.3g}" for i in range(0, len(ys), step_y)])
        ax.set_title(f"{method}, m={m}, {fmt_frequency(f)}, {zlabel}={z:g}", fontsize=8)
        ax.set_xlabel(xlabel, fontsize=8)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.set_facecolor("#dddddd")
    cbar = fig.colorbar(image, ax=axes.ravel().tolist(), shrink=0.8)
    cbar.set_label(f"success rate ({SUCCESS_CRITERION})")
    title = (
        "over separation x SNR"
        if map_name == "separation_snr"
        else "over relative strength x separation"
    )
    fig.suptitle(
        f"Two-return stability {title}: synthetic two-Dirac pixels through the sensor model\n"
        f"{SUCCESS_CRITERION}; grey = not run"
    )
    what = (
        "the separation below which a method stops resolving two returns, and how it shrinks "
        "as SNR rises"
        if map_name == "separation_snr"
        else "how weak a second return may get before it breaks the first return's range"
    )
    charts.save(
        fig,
        f"stability_{map_name}",
        f"Read {what}; yellow = always within 1 cm, dark = fails.",
    )


# --- sparse vs diffuse ----------------------------------------------------------------------------

COMPARED = ("pisarenko", "mese", "adaptive")
_KIND_ORDER = {"sparse": 0, "mixed": 1, "diffuse": 2}


def comparison_config(run, scene):
    """(m, f, snr) at which Pisarenko, MESE and adaptive are compared on one scene: the m of the
    scene's choice map if there is one, else the m of the run's choice maps (so that all scenes
    compare at one m), else the largest m all three share."""
    rows = [r for r in run.rows(scene=scene) if r["method"] in COMPARED]
    if not rows:
        return None
    schedule = frequency_schedule(run.rows(scene=scene))
    rows = on_schedule(rows, schedule)
    snr = reference_snr(rows)
    rows = [r for r in rows if r["snr_level"] == snr]
    present = {r["method"] for r in rows}
    common = set.intersection(*({r["m"] for r in rows if r["method"] == me} for me in present))
    if not common:
        return None
    mapped = sorted(m for (s, m) in run.choice_maps if s == scene and m in common)
    mapped = mapped or sorted(m for (s, m) in run.choice_maps if m in common)
    m = mapped[-1] if mapped else max(common)
    return m, schedule[m], snr


def chart_sparse_vs_diffuse(run, charts):
    scenes = sorted(
        (s for s in run.scenes() if comparison_config(run, s)),
        key=lambda s: (_KIND_ORDER.get(run.scene_kind(s), 3), s),
    )
    if not scenes or not any(run.scene_kind(s) in ("sparse", "diffuse") for s in scenes):
        charts.note(
            "sparse_vs_diffuse: skipped, no sparse or diffuse scene with Pisarenko/MESE/adaptive"
        )
        return
    metrics = [
        ("all_mae_m", "range MAE, all pixels [cm]", CM_PER_M),
        ("mp_mae_m", "range MAE, multipath pixels [cm]", CM_PER_M),
        ("cdf_error", "cumulative-density error (Kolmogorov, / b0)", 1.0),
    ]
    metrics = [
        mt
        for mt in metrics
        if any(r[mt[0]] is not None for r in run.results if r["method"] in COMPARED)
    ]
    # Side by side for a few scenes; one metric per row when the scenes make each panel wide.
    panel_width = max(5.0, 1.5 * len(scenes) + 1.5)
    stacked = len(scenes) > 3
    fig, axes = plt.subplots(
        len(metrics) if stacked else 1,
        1 if stacked else len(metrics),
        figsize=(panel_width, 3.6 * len(metrics) + 0.8)
        if stacked
        else (panel_width * len(metrics), 4.8),
        squeeze=False,
    )
    width = 0.8 / len(COMPARED)
    labels = []
    for si, scene in enumerate(scenes):
        m, f, snr = comparison_config(run, scene)
        labels.append(f"{scene}\n{run.scene_kind(scene)}, m={m}\n{f / 1e6:g} MHz")
    for ax, (key, ylabel, scale) in zip(axes.flat, metrics):
        for mi, method in enumerate(COMPARED):
            colour, _ = method_style(method)
            xs, ys = [], []
            for si, scene in enumerate(scenes):
                m, f, snr = comparison_config(run, scene)
                r = run.rows(scene=scene, method=method, m=m, base_frequency_hz=f, snr_level=snr)
                if r and r[0][key] is not None:
                    xs.append(si + (mi - 1) * width)
                    ys.append(r[0][key] * scale)
            bars = ax.bar(xs, ys, width=width, color=colour, label=method)
            ax.bar_label(bars, fmt="%.3g", fontsize=6, padding=1)
        ax.set_xticks(range(len(scenes)))
        ax.set_xticklabels(labels, fontsize=7)
        ax.set_ylabel(ylabel)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    snrs = {comparison_config(run, s)[2] for s in scenes}
    snr_text = fmt_snr(snrs.pop()) if len(snrs) == 1 else "SNR per scene as in the tables"
    fig.suptitle(
        "Sparse against diffuse scenes: Pisarenko (sparse model), MESE (diffuse model) and "
        f"adaptive side by side, {snr_text}\n(lower is better; each scene at the same m for the "
        "three methods)"
    )
    fig.tight_layout()
    charts.save(
        fig,
        "sparse_vs_diffuse",
        "Pisarenko should win on sparse scenes and MESE on diffuse ones; adaptive should match "
        "the better of the two on each (it models no more than the scene needs).",
    )
    chart_error_maps(run, scenes, charts)


def chart_error_maps(run, scenes, charts):
    cells = []
    for scene in scenes:
        m = comparison_config(run, scene)[0]
        maps = [run.error_maps.get((scene, m, me)) for me in COMPARED]
        if any(a is not None for a in maps):
            cells.append((scene, m, maps))
    if not cells:
        charts.note(
            "sparse_vs_diffuse_maps: skipped, maps/ has no error map of the compared methods"
        )
        return
    clip_cm = 5.0
    # Error bands [cm] rather than a continuous scale: easier to read off a pixel, and few
    # distinct colours keep the PNG (and the SVG's embedded image) small.
    bands_cm = [0, 0.25, 0.5, 1, 2, 3, clip_cm]
    fig, axes = plt.subplots(
        len(cells),
        len(COMPARED),
        figsize=(3.6 * len(COMPARED) + 1, 2.9 * len(cells) + 0.8),
        squeeze=False,
        layout="constrained",
    )
    cmap = matplotlib.colormaps["magma"].resampled(len(bands_cm) - 1).copy()
    cmap.set_over("white")
    cmap.set_bad("#969696")
    image = None
    for ri, (scene, m, maps) in enumerate(cells):
        for ci, (method, err) in enumerate(zip(COMPARED, maps)):
            ax = axes[ri, ci]
            ax.set_xticks([])
            ax.set_yticks([])
            if err is None:
                ax.text(0.5, 0.5, "no map", ha="center", va="center", transform=ax.transAxes)
            else:
                valid = err >= 0
                shown = np.ma.masked_where(~valid, err * CM_PER_M)
                image = ax.imshow(
                    shown,
                    cmap=cmap,
                    norm=BoundaryNorm(bands_cm, cmap.N),
                    interpolation="nearest",
                )
                mae = float(err[valid].mean() * CM_PER_M) if valid.any() else float("nan")
                ax.set_xlabel(f"MAE {mae:.3g} cm, {valid.mean():.0%} valid", fontsize=7)
            ax.set_title(f"{scene} ({run.scene_kind(scene)}), m={m}: {method}", fontsize=8)
    if image is not None:
        cbar = fig.colorbar(image, ax=axes.ravel().tolist(), shrink=0.6, aspect=30, extend="max")
        cbar.set_label(f"|range error| [cm] (white: above {clip_cm:g} cm; grey: invalid pixel)")
    fig.suptitle("Per-pixel |range error| of Pisarenko, MESE and adaptive on each scene")
    charts.save(
        fig,
        "sparse_vs_diffuse_maps",
        "Where in the image each model fails: bright pixels are large errors (multipath corners, "
        "edges; white: over 5 cm), grey pixels were flagged invalid.",
        dpi=80,  # per-pixel noise does not compress: 80 dpi keeps the file ~1/2 the size
    )


def chart_choice_maps(run, charts):
    if not run.choice_maps:
        charts.note("choice maps: skipped, maps/ has no *_choice.npy")
        return
    for (scene, m), codes in sorted(run.choice_maps.items()):
        shares = [float(np.mean(codes == c)) if codes.size else 0.0 for c in range(4)]
        fig, ax = plt.subplots(figsize=(7, 5.2))
        ax.imshow(
            codes,
            cmap=ListedColormap(CHOICE_COLOURS),
            vmin=-0.5,
            vmax=3.5,
            interpolation="nearest",
        )
        handles = [
            Patch(color=CHOICE_COLOURS[c], label=f"{bench_io.CHOICE_NAMES[c]}: {shares[c]:.1%}")
            for c in (1, 2, 3, 0)
        ]
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8)
        ax.set_xlabel("pixel column")
        ax.set_ylabel("pixel row")
        ax.set_title(
            f"{_scene_label(run, scene)}: adaptive model choice per pixel, m = {m}\n"
            f"{codes.shape[1]} x {codes.shape[0]} pixels; share of pixels per model in the legend"
        )
        dominant = max(range(4), key=lambda c: shares[c])
        charts.save(
            fig,
            f"choice_{scene}_m{m}",
            f"{scene} (m={m}, {run.scene_kind(scene)} scene): the model adaptive chose per pixel, "
            f"mostly {bench_io.CHOICE_NAMES[dominant]} ({shares[dominant]:.0%}); a sparse scene "
            "should need mostly single/sparse models, a diffuse one the diffuse model.",
        )


# --- entry point ----------------------------------------------------------------------------------


def generate(directory):
    """Writes every chart the inputs in `directory` allow; returns the ChartSet."""
    run = bench_io.BenchRun(directory)
    charts = ChartSet(os.path.join(directory, "charts"))
    for scene in run.scenes():
        chart_pareto(run, scene, charts)
        chart_error_vs_snr(run, scene, charts)
        chart_error_vs_m(run, scene, charts)
        chart_error_cdf(run, scene, charts)
    if run.errors is None:
        charts.note("error_cdf_*: skipped, no errors.csv")
    if run.stability is None:
        charts.note("stability_*: skipped, no stability.csv")
    else:
        for map_name in _STABILITY_AXES:
            chart_stability(run, map_name, charts)
    chart_sparse_vs_diffuse(run, charts)
    chart_choice_maps(run, charts)
    charts.write_index()
    return charts


def main(argv):
    if len(argv) != 2 or argv[1].startswith("-"):
        print("usage: charts.py DIR   (DIR: a `tofpipe bench --out` folder)", file=sys.stderr)
        return 1
    try:
        charts = generate(argv[1])
    except BenchDataError as e:
        print(f"charts: error: {e}", file=sys.stderr)
        return 2
    print(f"charts: wrote {len(charts.captions)} charts (PNG + SVG) to {charts.folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
