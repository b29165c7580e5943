"""Reads and validates a `tofpipe bench` output folder (the schema of docs/bench.md).

Every value is checked when it is read, so a malformed file fails here with one clear message
naming the file, the line, the column and the value — never later as a NaN in a chart or a
Python traceback deep inside matplotlib. Lengths are metres, times seconds, frequencies Hz; an
empty field means "not applicable" and is read as None.

Files (all optional except results.csv):
  results.csv     one row per configuration (scene x method x m x base frequency x SNR level)
  errors.csv      quantiles 0.00..1.00 of |range error| per configuration and pixel subset
  stability.csv   two-return success rates over (separation, SNR, relative strength) grids
  results.json    {"meta": {...}, "results": [...], "stability": [...]}; only meta is used here
  maps/*.npy      adaptive model choice (uint8) and |error| maps (float32, -1 = invalid)
"""

import csv
import json
import math
import os
import re

import numpy as np

# Methods in the order charts and tables list them (the baselines, cheapest first).
METHOD_ORDER = ["naive", "two_frequency", "two_dirac", "mese", "pisarenko", "adaptive"]
# Methods that estimate a transient density, so cdf_error applies to them (seed 000, Figs. 9/11).
TRANSIENT_METHODS = ("mese", "pisarenko", "adaptive")
KINDS = ("sparse", "diffuse", "mixed")
# Adaptive model choice codes of maps/<scene>_m<m>_choice.npy.
CHOICE_NAMES = {0: "flagged", 1: "single", 2: "sparse (Pisarenko)", 3: "diffuse (MESE)"}

NAME_RE = re.compile(r"^[a-z0-9_]+$")


class BenchDataError(ValueError):
    """A bench output file does not follow the schema; the message names file, line, column."""


# --- field parsers: each returns the value or raises ValueError with a short reason ------------


def _name(text):
    if not NAME_RE.match(text):
        raise ValueError("is not a name of [a-z0-9_]")
    return text


def _enum(*allowed):
    def parse(text):
        if text not in allowed:
            raise ValueError("is not one of " + ", ".join(allowed))
        return text

    return parse


def _int(minimum):
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise ValueError("is not an integer") from None
        if value < minimum:
            raise ValueError(f"is below the minimum {minimum}")
        return value

    return parse


def _float(minimum=None, maximum=None, positive=False):
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise ValueError("is not a number") from None
        if not math.isfinite(value):
            raise ValueError("is not finite (leave the field empty for 'not applicable')")
        if positive and value <= 0:
            raise ValueError("is not positive")
        if minimum is not None and value < minimum:
            raise ValueError(f"is below {minimum}")
        if maximum is not None and value > maximum:
            raise ValueError(f"is above {maximum}")
        return value

    return parse


def _optional(parse):
    def parse_optional(text):
        return None if text == "" else parse(text)

    return parse_optional


def _snr_level(text):
    # The nominal SNR of a configuration, or "scene" for the scene's own exposure.
    return "scene" if text == "scene" else _float(positive=True)(text)


_FRACTION = _float(0.0, 1.0)
_LENGTH = _float(0.0)

RESULTS_COLUMNS = {
    "scene": _name,
    "kind": _enum(*KINDS),
    "method": _name,
    "m": _int(1),
    "base_frequency_hz": _float(positive=True),
    "snr_level": _snr_level,
    "snr_measured": _optional(_float(0.0)),
    "takes": _int(1),
    "width": _int(0),
    "height": _int(0),
    "pixels": _int(0),
    "valid_fraction": _optional(_FRACTION),
    "all_mae_m": _optional(_LENGTH),
    "all_median_m": _optional(_LENGTH),
    "all_rmse_m": _optional(_LENGTH),
    "all_within_1cm": _optional(_FRACTION),
    "all_within_2cm": _optional(_FRACTION),
    "all_within_5cm": _optional(_FRACTION),
    "all_outlier_10cm": _optional(_FRACTION),
    "mp_pixels": _optional(_int(0)),
    "mp_mae_m": _optional(_LENGTH),
    "mp_median_m": _optional(_LENGTH),
    "mp_rmse_m": _optional(_LENGTH),
    "mp_within_1cm": _optional(_FRACTION),
    "mp_within_2cm": _optional(_FRACTION),
    "mp_within_5cm": _optional(_FRACTION),
    "mp_outlier_10cm": _optional(_FRACTION),
    "cdf_error": _optional(_float(0.0)),
    "crlb_range_m": _optional(_LENGTH),
    "ns_per_pixel_1t": _optional(_float(positive=True)),
    "pixels_per_s_1t": _optional(_float(positive=True)),
    "ns_per_pixel_all": _optional(_float(positive=True)),
    "pixels_per_s_all": _optional(_float(positive=True)),
    "threads_all": _optional(_int(1)),
    "choice_single": _optional(_FRACTION),
    "choice_sparse": _optional(_FRACTION),
    "choice_diffuse": _optional(_FRACTION),
    "choice_flagged": _optional(_FRACTION),
}

ERRORS_COLUMNS = {
    "scene": _name,
    "method": _name,
    "m": _int(1),
    "base_frequency_hz": _float(positive=True),
    "snr_level": _snr_level,
    "subset": _enum("all", "multipath"),
    "quantile": _FRACTION,
    "error_m": _optional(_LENGTH),
}

STABILITY_COLUMNS = {
    "map": _enum("separation_snr", "strength_separation"),
    "method": _name,
    "m": _int(1),
    "base_frequency_hz": _float(positive=True),
    "separation_m": _LENGTH,
    "snr": _float(positive=True),
    "relative_strength": _float(0.0),
    "trials": _int(0),
    "success_rate": _optional(_FRACTION),
    "success_rate_both": _optional(_FRACTION),
}


def read_csv(path, columns):
    """Reads `path` into a list of dicts typed by `columns`; raises BenchDataError on any flaw.

    Extra columns are ignored (a newer runner may add some); missing ones are an error.
    """
    name = os.path.basename(path)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            lines = list(csv.reader(f))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise BenchDataError(f"{path}: cannot read: {e}") from None
    if not lines:
        raise BenchDataError(f"{path}: empty file, expected a header row")
    header = [h.strip() for h in lines[0]]
    missing = [c for c in columns if c not in header]
    if missing:
        raise BenchDataError(
            f"{path}: header lacks column(s) {', '.join(missing)} (found: {', '.join(header)})"
        )
    index = {c: header.index(c) for c in columns}
    rows = []
    for line_no, fields in enumerate(lines[1:], start=2):
        if not fields or all(f.strip() == "" for f in fields):
            continue  # a trailing blank line
        if len(fields) != len(header):
            raise BenchDataError(
                f"{path}: line {line_no}: {len(fields)} fields, the header has {len(header)}"
            )
        row = {}
        for column, parse in columns.items():
            text = fields[index[column]].strip()
            try:
                row[column] = parse(text)
            except ValueError as e:
                raise BenchDataError(
                    f"{name}: line {line_no}, column '{column}': value '{text}' {e} ({path})"
                ) from None
        rows.append(row)
    return rows


def _check_results(path, rows):
    # One row per configuration: a duplicate would silently overwrite a point in the charts.
    seen = {}
    for i, r in enumerate(rows):
        key = config_key(r)
        if key in seen:
            raise BenchDataError(
                f"{os.path.basename(path)}: lines {seen[key] + 2} and {i + 2} are the same "
                f"configuration {key} ({path})"
            )
        seen[key] = i
    if not rows:
        raise BenchDataError(f"{path}: no configuration rows")


ALL_STATISTICS = [c for c in RESULTS_COLUMNS if c.startswith("all_")]
MP_STATISTICS = [c for c in RESULTS_COLUMNS if c.startswith("mp_") and c != "mp_pixels"]


def _blank_empty_statistics(row):
    """Statistics over zero pixels are 'not applicable' (None), whatever number the file holds:
    a method that flagged every pixel must not look perfect (MAE 0) in a chart or a table."""
    if row["valid_fraction"] == 0 or row["pixels"] == 0:
        for c in ALL_STATISTICS + MP_STATISTICS + ["cdf_error"]:
            row[c] = None
    if row["mp_pixels"] == 0:
        for c in MP_STATISTICS:
            row[c] = None


def config_key(row):
    """The identity of a configuration: (scene, method, m, base_frequency_hz, snr_level)."""
    return (row["scene"], row["method"], row["m"], row["base_frequency_hz"], row["snr_level"])


class BenchRun:
    """Everything one `tofpipe bench` run wrote, validated; absent optional parts are empty."""

    def __init__(self, directory):
        self.directory = directory
        results_path = os.path.join(directory, "results.csv")
        if not os.path.isfile(results_path):
            raise BenchDataError(f"{results_path}: not found (is {directory} a bench output?)")
        self.results = read_csv(results_path, RESULTS_COLUMNS)
        _check_results(results_path, self.results)
        for row in self.results:
            _blank_empty_statistics(row)
        self.errors = self._optional_csv("errors.csv", ERRORS_COLUMNS)
        self.stability = self._optional_csv("stability.csv", STABILITY_COLUMNS)
        self.meta = self._read_meta()
        self.choice_maps, self.error_maps = self._find_maps()

    def _optional_csv(self, name, columns):
        path = os.path.join(self.directory, name)
        return read_csv(path, columns) if os.path.isfile(path) else None

    def _read_meta(self):
        path = os.path.join(self.directory, "results.json")
        if not os.path.isfile(path):
            return {}
        try:
            with open(path, encoding="utf-8") as f:
                doc = json.load(f)
        except (OSError, ValueError) as e:
            raise BenchDataError(f"{path}: not valid JSON: {e}") from None
        meta = doc.get("meta") if isinstance(doc, dict) else None
        if not isinstance(meta, dict):
            raise BenchDataError(f"{path}: field 'meta' is missing or not an object")
        return meta

    def _find_maps(self):
        """({(scene, m): choice map}, {(scene, m, method): error map}) of maps/*.npy, each
        validated now so that a bad map fails before any chart is drawn."""
        folder = os.path.join(self.directory, "maps")
        choice, error = {}, {}
        if not os.path.isdir(folder):
            return choice, error
        scenes = {r["scene"] for r in self.results}
        methods = {r["method"] for r in self.results}
        for entry in sorted(os.listdir(folder)):
            path = os.path.join(folder, entry)
            m = re.match(r"^(.+)_m(\d+)_choice\.npy$", entry)
            if m and m.group(1) in scenes:
                choice[(m.group(1), int(m.group(2)))] = load_choice_map(path)
                continue
            m = re.match(r"^(.+)_m(\d+)_([a-z0-9_]+)_error\.npy$", entry)
            if m and m.group(1) in scenes and m.group(3) in methods:
                error[(m.group(1), int(m.group(2)), m.group(3))] = load_error_map(path)
        return choice, error

    # --- convenience views -------------------------------------------------------------------

    def scenes(self):
        """Scene names in first-seen order."""
        return list(dict.fromkeys(r["scene"] for r in self.results))

    def scene_kind(self, scene):
        return next(r["kind"] for r in self.results if r["scene"] == scene)

    def rows(self, **match):
        return [r for r in self.results if all(r[k] == v for k, v in match.items())]


def methods_in(rows):
    """The methods of `rows`, known ones in METHOD_ORDER, unknown ones after them by name."""
    present = {r["method"] for r in rows}
    known = [m for m in METHOD_ORDER if m in present]
    return known + sorted(present - set(known))


def load_choice_map(path):
    """uint8 H x W with codes 0..3 (CHOICE_NAMES); raises BenchDataError otherwise."""
    a = _load_npy(path)
    if a.dtype != np.uint8 or a.ndim != 2:
        raise BenchDataError(f"{path}: expected a 2-D uint8 array, found {a.ndim}-D {a.dtype}")
    if a.size and int(a.max()) > 3:
        raise BenchDataError(f"{path}: choice code {int(a.max())} outside 0..3")
    return a


def load_error_map(path):
    """float32 H x W |error| [m], -1 where invalid; NaN or other negatives are rejected."""
    a = _load_npy(path)
    if a.dtype != np.float32 or a.ndim != 2:
        raise BenchDataError(f"{path}: expected a 2-D float32 array, found {a.ndim}-D {a.dtype}")
    if not np.all(np.isfinite(a)):
        raise BenchDataError(f"{path}: contains NaN or infinity (invalid pixels must be -1)")
    bad = (a < 0) & (a != -1)
    if np.any(bad):
        raise BenchDataError(f"{path}: negative value {float(a[bad][0])} other than -1 (invalid)")
    return a


def _load_npy(path):
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError) as e:
        raise BenchDataError(f"{path}: not a readable .npy file: {e}") from None
