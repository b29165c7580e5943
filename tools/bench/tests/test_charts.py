#!/usr/bin/env python3
"""Tests of tools/bench/charts.py and report.py on a synthetic bench folder (synthetic_run.py).

Checks: every chart exists as a valid PNG (signature) and SVG (parses as XML with an <svg> root);
the Pareto front on a hand-checked set; the resolution limit of the stability findings;
RESULTS.md has its tables, provenance and an existing image behind every link; a malformed CSV
fails with a message naming the file, the column and the value; absent optional inputs skip
their charts with a note instead of failing. Run: python3 tools/bench/tests/test_charts.py
"""

import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
BENCH = os.path.dirname(HERE)
sys.path.insert(0, BENCH)
sys.path.insert(0, HERE)

import interpreter  # noqa: E402

interpreter.require_numpy_matplotlib()

import bench_io  # noqa: E402
import charts  # noqa: E402
import synthetic_run  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def expected_charts():
    names = ["stability_separation_snr", "stability_strength_separation", "sparse_vs_diffuse"]
    names.append("sparse_vs_diffuse_maps")
    for scene, _ in synthetic_run.SCENES:
        names += [f"pareto_{scene}", f"error_vs_snr_{scene}", f"error_vs_m_{scene}"]
        names += [f"error_cdf_{scene}", f"choice_{scene}_m{synthetic_run.MAP_M}"]
    return names


def run_script(script, *args):
    return subprocess.run(
        [sys.executable, os.path.join(BENCH, script), *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def assert_valid_png(test, path):
    with open(path, "rb") as f:
        test.assertEqual(f.read(8), PNG_SIGNATURE, f"{path} is not a PNG")
    test.assertGreater(os.path.getsize(path), 2000, f"{path} is suspiciously small")


def assert_valid_svg(test, path):
    root = ET.parse(path).getroot()
    test.assertTrue(root.tag.endswith("svg"), f"{path}: root element is {root.tag}, not svg")


class ParetoFrontTest(unittest.TestCase):
    def test_known_set(self):
        # (throughput px/s, error m). Front by hand: (10, 1) most accurate, (50, 3) beats (50, 4)
        # and (100, 5) is next, (300, 8) fastest; (200, 8) is dominated by (300, 8), the None
        # point is ignored.
        points = [(100, 5), (50, 3), (200, 8), (50, 4), (10, 1), (300, 8), (10, 2), (None, 1)]
        self.assertEqual(charts.pareto_front(points), [4, 1, 0, 5])

    def test_duplicates_and_single_point(self):
        self.assertEqual(charts.pareto_front([(5, 1), (5, 1)]), [0])
        self.assertEqual(charts.pareto_front([(5, 1)]), [0])
        self.assertEqual(charts.pareto_front([]), [])
        # One point better in both: it alone is the front.
        self.assertEqual(charts.pareto_front([(1, 9), (9, 1), (5, 5)]), [1])

    def test_resolution_limit(self):
        seps = [0.02, 0.05, 0.1, 0.2]
        self.assertEqual(charts.resolution_limit(seps, [0.1, 0.95, 0.5, 1.0]), 0.2)
        self.assertEqual(charts.resolution_limit(seps, [0.1, 0.95, 0.92, 1.0]), 0.05)
        self.assertIsNone(charts.resolution_limit(seps, [1.0, 1.0, 1.0, 0.5]))

    def test_reference_configuration(self):
        # Per m the base frequency with the most rows: m = 3 has 23 MHz twice and 16 MHz once.
        rows = [
            {"m": m, "snr_level": s, "base_frequency_hz": f}
            for m, s, f in [(3, 10.0, 23e6), (3, 30.0, 23e6), (3, 30.0, 16e6), (5, 100.0, 20e6)]
        ]
        schedule = charts.frequency_schedule(rows)
        self.assertEqual(schedule, {3: 23e6, 5: 20e6})
        # A tie at m = 4 (one row each) goes to 23 MHz, the frequency with most rows overall.
        tie = rows + [{"m": 4, "snr_level": 30.0, "base_frequency_hz": f} for f in (16e6, 23e6)]
        self.assertEqual(charts.frequency_schedule(tie)[4], 23e6)
        self.assertEqual(len(charts.on_schedule(rows, schedule)), 3)
        self.assertEqual(charts.fmt_schedule({2: 23e6, 3: 23e6, 4: 23e6, 5: 20e6}),
                         "f = 23 MHz (m 2–4), 20 MHz (m 5)")  # fmt: skip
        self.assertEqual(charts.fmt_schedule({4: 23e6}), "f = 23 MHz")
        self.assertEqual(charts.reference_snr(rows), 30.0)
        self.assertEqual(charts.reference_snr(rows + [{"snr_level": "scene"}]), "scene")


class ChartsAndReportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="tofpipe-bench-charts-")
        cls.run_dir = synthetic_run.make_run(os.path.join(cls.tmp, "run"))
        cls.charts = run_script("charts.py", cls.run_dir)
        cls.docs = os.path.join(cls.tmp, "docs")
        os.makedirs(cls.docs)
        cls.md_path = os.path.join(cls.docs, "RESULTS.md")
        cls.report = run_script("report.py", cls.run_dir, "--out", cls.md_path)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_every_chart_is_a_valid_png_and_svg(self):
        self.assertEqual(self.charts.returncode, 0, self.charts.stderr)
        folder = os.path.join(self.run_dir, "charts")
        for name in expected_charts():
            with self.subTest(chart=name):
                assert_valid_png(self, os.path.join(folder, f"{name}.png"))
                assert_valid_svg(self, os.path.join(folder, f"{name}.svg"))

    def test_report_has_tables_provenance_and_images(self):
        self.assertEqual(self.report.returncode, 0, self.report.stderr)
        with open(self.md_path, encoding="utf-8") as f:
            md = f.read()
        expected = [
            "Generated file",
            "tofpipe bench --suite bench/suites/synthetic.yaml",
            "0123456789abcdef0123456789abcdef01234567",  # the commit from results.json
            "| metric | best | value | adaptive | adaptive / best |",
            "| method | m | f [MHz] | SNR | SNR meas. |",
            "## Stability findings",
            "f = 23 MHz (m 2–3), 20 MHz (m 4)",  # the per-m base frequency of synthetic_run
        ]
        # The best MAE on the sparse scene at its own exposure, from synthetic_run's formula.
        mae, method, m = min(
            (synthetic_run._mae("sparse", me, m, synthetic_run.SCENE_SNR), me, m)
            for me in synthetic_run.METHODS
            for m in synthetic_run.MS
        )
        expected.append(f"| MAE, all pixels [cm] | {method} m={m} | {mae * 100:.3g} |")
        for text in expected:
            self.assertTrue(text in md, f"RESULTS.md lacks: {text}")
        links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
        self.assertEqual(sorted(os.path.basename(p)[:-4] for p in links), sorted(expected_charts()))
        for link in links:
            path = os.path.join(self.docs, link)
            with self.subTest(link=link):
                assert_valid_png(self, path)
                assert_valid_svg(self, path[:-4] + ".svg")


class MalformedInputTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="tofpipe-bench-bad-")
        self.run_dir = synthetic_run.make_run(os.path.join(self.tmp, "run"))

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def _corrupt(self, name, column, value, row=3):
        path = os.path.join(self.run_dir, name)
        with open(path, newline="", encoding="utf-8") as f:
            lines = list(csv.reader(f))
        lines[row][lines[0].index(column)] = value
        with open(path, "w", newline="", encoding="utf-8") as f:
            csv.writer(f, lineterminator="\n").writerows(lines)
        return row + 1  # the line number in the file (the header is line 1)

    def test_bad_number_names_file_column_and_value(self):
        line = self._corrupt("results.csv", "all_mae_m", "1.2.3")
        for script, args in (("charts.py", []), ("report.py", ["--out", f"{self.tmp}/R.md"])):
            with self.subTest(script=script):
                r = run_script(script, self.run_dir, *args)
                self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
                self.assertIn("results.csv", r.stderr)
                self.assertIn(f"line {line}", r.stderr)
                self.assertIn("'all_mae_m'", r.stderr)
                self.assertIn("'1.2.3'", r.stderr)
                self.assertNotIn("Traceback", r.stderr)

    def test_out_of_range_fraction_and_nan(self):
        self._corrupt("stability.csv", "success_rate", "1.5")
        r = run_script("charts.py", self.run_dir)
        self.assertEqual(r.returncode, 2)
        self.assertRegex(r.stderr, r"stability\.csv: line \d+, column 'success_rate': value '1\.5'")
        self._corrupt("stability.csv", "success_rate", "0.5")
        self._corrupt("errors.csv", "error_m", "nan")
        r = run_script("charts.py", self.run_dir)
        self.assertEqual(r.returncode, 2)
        self.assertRegex(
            r.stderr, r"errors\.csv: line \d+, column 'error_m': value 'nan' is not fin"
        )

    def test_missing_column_and_bad_kind(self):
        self._corrupt("results.csv", "kind", "foggy")
        r = run_script("charts.py", self.run_dir)
        self.assertEqual(r.returncode, 2)
        self.assertIn("column 'kind': value 'foggy' is not one of sparse, diffuse, mixed", r.stderr)
        path = os.path.join(self.run_dir, "results.csv")
        with open(path, encoding="utf-8") as f:
            text = f.read().replace("pixels_per_s_all", "pixels_per_second", 1)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        r = run_script("charts.py", self.run_dir)
        self.assertEqual(r.returncode, 2)
        self.assertIn("header lacks column(s) pixels_per_s_all", r.stderr)

    def test_zero_valid_pixels_are_not_applicable(self):
        # A method that flagged every pixel must not look perfect: its statistics become None.
        line = self._corrupt("results.csv", "valid_fraction", "0")
        self._corrupt("results.csv", "all_mae_m", "0")
        run = bench_io.BenchRun(self.run_dir)
        row = run.results[line - 2]
        self.assertIsNone(row["all_mae_m"])
        self.assertIsNone(row["mp_mae_m"])
        self.assertIsNone(row["cdf_error"])
        self.assertIsNotNone(row["pixels_per_s_all"])

    def test_nan_in_error_map_is_rejected(self):
        import numpy as np

        path = os.path.join(self.run_dir, "maps", "corner_sparse_m3_mese_error.npy")
        a = np.load(path)
        a[2, 2] = np.nan
        np.save(path, a)
        r = run_script("charts.py", self.run_dir)
        self.assertEqual(r.returncode, 2)
        self.assertIn("corner_sparse_m3_mese_error.npy: contains NaN", r.stderr)

    def test_absent_optional_inputs_are_skipped_with_a_note(self):
        for name in ("stability.csv", "errors.csv", "results.json"):
            os.remove(os.path.join(self.run_dir, name))
        shutil.rmtree(os.path.join(self.run_dir, "maps"))
        r = run_script("charts.py", self.run_dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("stability_*: skipped, no stability.csv", r.stdout)
        self.assertIn("error_cdf_*: skipped, no errors.csv", r.stdout)
        self.assertIn("choice maps: skipped", r.stdout)
        folder = os.path.join(self.run_dir, "charts")
        self.assertTrue(os.path.isfile(os.path.join(folder, "pareto_corner_sparse.svg")))
        self.assertFalse(os.path.exists(os.path.join(folder, "stability_separation_snr.png")))
        md = os.path.join(self.tmp, "R.md")
        r = run_script("report.py", self.run_dir, "--out", md)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(md, encoding="utf-8") as f:
            self.assertIn("Charts not drawn for lack of input", f.read())


if __name__ == "__main__":
    unittest.main(verbosity=2)
