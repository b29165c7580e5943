"""Writes a small synthetic `tofpipe bench` output folder in the exact schema of docs/bench.md.

Only for the tests of charts.py and report.py: the numbers have plausible shapes (error falls
with SNR towards a CRLB-like floor, Pisarenko is better on the sparse scene and MESE on the
diffuse one, success rises with separation) but come from formulas here, not from a run.
"""

import csv
import json
import os

import numpy as np

SCENES = [("corner_sparse", "sparse"), ("fog_diffuse", "diffuse")]
METHODS = ["mese", "pisarenko", "adaptive"]
MS = [2, 3, 4]
SNRS = [10.0, 30.0, 100.0]
# Like bench/suites/full.yaml: "scene" = the scene's own exposure (here SNR 50), a base frequency
# per m (m·f within the light's limit), and one off-schedule frequency at m = 3.
SCENE_SNR = 50.0
FREQUENCY_HZ = {2: 23e6, 3: 23e6, 4: 20e6}
OFF_SCHEDULE = (3, 16e6, "scene")
FREQUENCY_HZ_STABILITY = 23e6
MAP_M = 3
WIDTH, HEIGHT = 16, 12

RESULTS_HEADER = (
    "scene,kind,method,m,base_frequency_hz,snr_level,snr_measured,takes,width,height,pixels,"
    "valid_fraction,all_mae_m,all_median_m,all_rmse_m,all_within_1cm,all_within_2cm,"
    "all_within_5cm,all_outlier_10cm,mp_pixels,mp_mae_m,mp_median_m,mp_rmse_m,mp_within_1cm,"
    "mp_within_2cm,mp_within_5cm,mp_outlier_10cm,cdf_error,crlb_range_m,ns_per_pixel_1t,"
    "pixels_per_s_1t,ns_per_pixel_all,pixels_per_s_all,threads_all,choice_single,choice_sparse,"
    "choice_diffuse,choice_flagged"
).split(",")


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.9g}"
    return str(v)


def _write_csv(path, header, rows):
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow([_fmt(r[h]) for h in header])


# Per-method synthetic cost [ns per pixel per m] and two-return resolution [m].
COST_NS = {"naive": 5.0, "two_frequency": 8.0, "two_dirac": 12.0, "mese": 180.0}
COST_NS.update({"pisarenko": 90.0, "adaptive": 120.0})
RESOLVE_M = {"naive": 10.0, "two_frequency": 5.0, "two_dirac": 0.3, "mese": 0.12}
RESOLVE_M.update({"pisarenko": 0.05, "adaptive": 0.06})


def _mae(kind, method, m, snr):
    # Noise part falls as 1/SNR; the model-mismatch floor depends on scene kind and method.
    floor = {
        ("sparse", "naive"): 0.3,
        ("diffuse", "naive"): 0.5,
        ("sparse", "two_frequency"): 0.1,
        ("diffuse", "two_frequency"): 0.2,
        ("sparse", "two_dirac"): 0.004,
        ("diffuse", "two_dirac"): 0.02,
        ("sparse", "pisarenko"): 0.002,
        ("sparse", "mese"): 0.008,
        ("sparse", "adaptive"): 0.0025,
        ("diffuse", "pisarenko"): 0.03,
        ("diffuse", "mese"): 0.006,
        ("diffuse", "adaptive"): 0.0065,
    }[(kind, method)]
    return floor * 3.0 / m + 0.4 / snr * (1.0 + 0.1 * m)


def make_run(directory):
    """Creates `directory` with results.csv, errors.csv, stability.csv, results.json, maps/."""
    os.makedirs(os.path.join(directory, "maps"), exist_ok=True)
    rng = np.random.default_rng(6)
    results, errors = [], []
    quantiles = [round(q / 100.0, 2) for q in range(101)]
    for scene, kind in SCENES:
        for method in METHODS:
            for m in MS:
                configs = [(FREQUENCY_HZ[m], snr) for snr in SNRS + ["scene"]]
                if m == OFF_SCHEDULE[0]:
                    configs.append(OFF_SCHEDULE[1:])
                for f, level in configs:
                    snr = SCENE_SNR if level == "scene" else level
                    mae = _mae(kind, method, m, snr) * (1.3 if f == OFF_SCHEDULE[1] else 1.0)
                    cost_ns = COST_NS[method] * m
                    adaptive = method == "adaptive"
                    sparse_share = 0.7 if kind == "sparse" else 0.1
                    row = {
                        "scene": scene,
                        "kind": kind,
                        "method": method,
                        "m": m,
                        "base_frequency_hz": f,
                        "snr_level": level,
                        "snr_measured": snr * 0.93,
                        "takes": 4,
                        "width": WIDTH,
                        "height": HEIGHT,
                        "pixels": WIDTH * HEIGHT,
                        "valid_fraction": 0.98,
                        "all_mae_m": mae,
                        "all_median_m": mae * 0.7,
                        "all_rmse_m": mae * 1.4,
                        "all_within_1cm": min(1.0, 0.01 / mae * 0.6),
                        "all_within_2cm": min(1.0, 0.02 / mae * 0.6),
                        "all_within_5cm": min(1.0, 0.05 / mae * 0.6),
                        "all_outlier_10cm": min(1.0, mae / 0.5),
                        "mp_pixels": 40,
                        "mp_mae_m": mae * 2.0,
                        "mp_median_m": mae * 1.5,
                        "mp_rmse_m": mae * 2.6,
                        "mp_within_1cm": min(1.0, 0.01 / mae * 0.3),
                        "mp_within_2cm": min(1.0, 0.02 / mae * 0.3),
                        "mp_within_5cm": min(1.0, 0.05 / mae * 0.3),
                        "mp_outlier_10cm": min(1.0, mae / 0.25),
                        "cdf_error": 0.02 + mae,
                        "crlb_range_m": 0.15 / (snr * 0.93) / np.sqrt(m),
                        "ns_per_pixel_1t": cost_ns,
                        "pixels_per_s_1t": 1e9 / cost_ns,
                        "ns_per_pixel_all": cost_ns / 1.9,
                        "pixels_per_s_all": 1.9e9 / cost_ns,
                        "threads_all": 2,
                        "choice_single": 0.1 if adaptive else None,
                        "choice_sparse": sparse_share if adaptive else None,
                        "choice_diffuse": 0.88 - sparse_share if adaptive else None,
                        "choice_flagged": 0.02 if adaptive else None,
                    }
                    results.append(row)
                    for subset, scale in (("all", 1.0), ("multipath", 2.0)):
                        e = np.sort(np.abs(rng.normal(0.0, mae * 1.25 * scale, 500)))
                        for q in quantiles:
                            errors.append(
                                {
                                    "scene": scene,
                                    "method": method,
                                    "m": m,
                                    "base_frequency_hz": f,
                                    "snr_level": level,
                                    "subset": subset,
                                    "quantile": q,
                                    "error_m": float(np.quantile(e, q)),
                                }
                            )
        codes = rng.choice(
            4, size=(HEIGHT, WIDTH), p=[0.02, 0.1, sparse_share, 0.88 - sparse_share]
        )
        np.save(
            os.path.join(directory, "maps", f"{scene}_m{MAP_M}_choice.npy"), codes.astype(np.uint8)
        )
        for method in METHODS:
            err = np.abs(rng.normal(0, _mae(kind, method, MAP_M, 30.0), (HEIGHT, WIDTH)))
            err = err.astype(np.float32)
            err[0, :3] = -1.0  # invalid pixels
            np.save(os.path.join(directory, "maps", f"{scene}_m{MAP_M}_{method}_error.npy"), err)
    _write_csv(os.path.join(directory, "results.csv"), RESULTS_HEADER, results)
    _write_csv(
        os.path.join(directory, "errors.csv"),
        "scene,method,m,base_frequency_hz,snr_level,subset,quantile,error_m".split(","),
        errors,
    )
    stability = []
    separations = [0.02, 0.05, 0.1, 0.2, 0.4]
    for method in METHODS:
        resolve = RESOLVE_M[method]
        for snr in SNRS:
            for sep in separations:
                rate = float(np.clip((sep / resolve) * (snr / 30.0) ** 0.3 - 0.3, 0, 1))
                stability.append(_stability_row("separation_snr", method, sep, snr, 0.5, rate))
        for strength in [0.1, 0.25, 0.5, 1.0]:
            for sep in separations:
                rate = float(np.clip(sep / resolve * (1.2 - 0.5 * strength), 0, 1))
                stability.append(
                    _stability_row("strength_separation", method, sep, 30.0, strength, rate)
                )
    _write_csv(
        os.path.join(directory, "stability.csv"),
        "map,method,m,base_frequency_hz,separation_m,snr,relative_strength,trials,success_rate,"
        "success_rate_both".split(","),
        stability,
    )
    meta = {
        "suite": "bench/suites/synthetic.yaml",
        "date": "2026-12-21T12:00:00Z",
        "git_commit": "0123456789abcdef0123456789abcdef01234567",
        "host": "testhost",
        "cpu_model": "Synthetic CPU @ 2.6GHz",
        "cores": 2,
        "threads_all": 2,
        "build_type": "Release",
        "wall_s": 12.5,
        "cpu_s": 23.0,
    }
    with open(os.path.join(directory, "results.json"), "w", encoding="utf-8") as f:
        json.dump({"meta": meta, "results": results, "stability": stability}, f, indent=1)
    return directory


def _stability_row(map_name, method, sep, snr, strength, rate):
    return {
        "map": map_name,
        "method": method,
        "m": MAP_M,
        "base_frequency_hz": FREQUENCY_HZ_STABILITY,
        "separation_m": sep,
        "snr": snr,
        "relative_strength": strength,
        "trials": 200,
        "success_rate": rate,
        "success_rate_both": rate * 0.8,
    }
