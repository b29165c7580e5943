#!/usr/bin/env python3
"""Tests of msggen.py: a good definition generates headers that compile (their static_asserts
hold), malformed ones fail with "<file>:<line>: error: ..." and the layout hash follows layout.

Usage: test_msggen.py [--cxx <c++ compiler>]   (without --cxx the compile test is skipped)
"""

import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
MSGGEN = os.path.join(HERE, "msggen.py")
CXX = None

GOOD_POINT = """# A small good message.
version 3
const uint32 N = 4
const uint32 TOTAL = N * 2 + 1        # 9
const float64 SCALE = 0.5             # [m]
uint8 flag                             # padding follows
float64 x_m                            # [m]
float32[TOTAL] values                  # [a.u.]
char[16] label
"""
GOOD_OUTER = """version 1
Inner inner
uint16[Inner.COUNT] more
bool valid
"""
GOOD_INNER = """version 2
const uint32 COUNT = 3
int64 stamp_ns
int8 tiny
"""


def run_gen(files, outdir):
    return subprocess.run([sys.executable, MSGGEN, "--out", outdir] + files,
                          capture_output=True, text=True)


class MsggenTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, name, text):
        path = os.path.join(self.dir, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def generate(self, files):
        out = os.path.join(self.dir, "out")
        result = run_gen(files, out)
        return result, os.path.join(out, "tofpipe", "msgs")

    def header(self, outdir, name):
        with open(os.path.join(outdir, name)) as f:
            return f.read()

    def hash_of(self, outdir, name):
        text = self.header(outdir, name)
        line = next(l for l in text.splitlines() if "kLayoutHash" in l)
        return line.split("=")[1].strip().rstrip(";")

    def expect_error(self, name, text, line, needle, extra=()):
        path = self.write(name, text)
        result, _ = self.generate([path] + list(extra))
        self.assertEqual(result.returncode, 1, result.stderr)
        self.assertIn(f"{path}:{line}: error:", result.stderr)
        self.assertIn(needle, result.stderr)

    def test_good_message_generates_expected_layout(self):
        result, out = self.generate([self.write("Point.msg", GOOD_POINT)])
        self.assertEqual(result.returncode, 0, result.stderr)
        text = self.header(out, "point.hpp")
        self.assertIn("struct Point {", text)
        self.assertIn("static constexpr std::uint32_t kVersion = 3u;", text)
        self.assertIn("static constexpr std::uint32_t TOTAL = 9u;", text)
        self.assertIn("std::array<float, 9> values;  // [a.u.]", text)
        # uint8 at 0, float64 aligned to 8, 9 floats at 16..52, char[16] at 52, size 72 (align 8)
        self.assertIn("offsetof(Point, x_m) == 8u", text)
        self.assertIn("offsetof(Point, values) == 16u", text)
        self.assertIn("offsetof(Point, label) == 52u", text)
        self.assertIn("sizeof(Point) == 72u", text)
        registry = self.header(out, "registry.hpp")
        self.assertIn('{"Point", 3u, ', registry)

    def test_nested_types_resolve_across_files_and_compile(self):
        files = [self.write("Outer.msg", GOOD_OUTER), self.write("Inner.msg", GOOD_INNER),
                 self.write("Point.msg", GOOD_POINT)]
        result, out = self.generate(files)
        self.assertEqual(result.returncode, 0, result.stderr)
        outer = self.header(out, "outer.hpp")
        self.assertIn('#include "tofpipe/msgs/inner.hpp"', outer)
        self.assertIn("std::array<std::uint16_t, 3> more;", outer)
        if CXX is None:
            self.skipTest("no --cxx given: compile check skipped")
        source = self.write("use.cpp", '#include "tofpipe/msgs/all.hpp"\n'
                            "static_assert(tofpipe::msgs::kMessageTypes.size() == 3);\n"
                            "static_assert(sizeof(tofpipe::msgs::Outer) == 24);\n"
                            "int main() { return 0; }\n")
        compiled = subprocess.run([CXX, "-std=c++20", "-fsyntax-only", "-Wall", "-Wextra", "-Werror",
                                   "-I", os.path.join(self.dir, "out"), source],
                                  capture_output=True, text=True)
        self.assertEqual(compiled.returncode, 0, compiled.stderr)

    def test_hash_changes_with_each_layout_change(self):
        base_result, out = self.generate([self.write("Point.msg", GOOD_POINT)])
        self.assertEqual(base_result.returncode, 0)
        base = self.hash_of(out, "point.hpp")
        variants = {
            "renamed field": GOOD_POINT.replace("x_m", "y_m"),
            "changed type": GOOD_POINT.replace("float64 x_m", "float32 x_m"),
            "changed array size": GOOD_POINT.replace("N * 2 + 1", "N * 2 + 2"),
            "reordered fields": GOOD_POINT.replace("uint8 flag                             # padding follows\n", "")
            + "uint8 flag\n",
            "changed version": GOOD_POINT.replace("version 3", "version 4"),
        }
        seen = {base}
        for what, text in variants.items():
            result, out = self.generate([self.write("Point.msg", text)])
            self.assertEqual(result.returncode, 0, result.stderr)
            h = self.hash_of(out, "point.hpp")
            self.assertNotIn(h, seen, what)
            seen.add(h)
        # comments and units do not change the layout
        result, out = self.generate([self.write("Point.msg", GOOD_POINT.replace("[m]", "[mm]"))])
        self.assertEqual(self.hash_of(out, "point.hpp"), base)

    def test_nested_change_changes_outer_hash(self):
        inner = self.write("Inner.msg", GOOD_INNER)
        outer = self.write("Outer.msg", GOOD_OUTER)
        _, out = self.generate([inner, outer])
        before = self.hash_of(out, "outer.hpp")
        self.write("Inner.msg", GOOD_INNER.replace("int8 tiny", "int16 tiny"))
        _, out = self.generate([inner, outer])
        self.assertNotEqual(self.hash_of(out, "outer.hpp"), before)

    def test_unknown_type(self):
        self.expect_error("Bad.msg", "version 1\nuint8 ok\nfloat17 speed\n", 3, "unknown type 'float17'")

    def test_bad_array_sizes(self):
        self.expect_error("Bad.msg", "version 1\nuint8[0] zero\n", 2, "must be a positive integer")
        self.expect_error("Bad.msg", "version 1\nuint8[] open\n", 2, "needs a fixed size")
        self.expect_error("Bad.msg", "version 1\nuint8[NOPE] x\n", 2, "unknown constant 'NOPE'")
        self.expect_error("Bad.msg", "version 1\nuint8[2.5] x\n", 2, "non-integer literal")
        self.expect_error("Bad.msg", "version 1\nuint8[7 / 2] x\n", 2, "inexact integer division")
        self.expect_error("Bad.msg", "version 1\nuint8[3 -] x\n", 2, "malformed expression")

    def test_duplicate_field(self):
        self.expect_error("Bad.msg", "version 1\nuint8 a\n# c\nuint16 a\n", 4,
                          "duplicate field 'a' (first defined on line 2)")

    def test_other_errors(self):
        self.expect_error("Bad.msg", "uint8 a\n", 1, "missing 'version N' line")
        self.expect_error("Bad.msg", "version 1\nversion 2\n", 2, "duplicate 'version'")
        self.expect_error("Bad.msg", "version 1\nuint8 BadName\n", 2, "must be snake_case")
        self.expect_error("Bad.msg", "version 1\nchar name\n", 2, "fixed string")
        self.expect_error("Bad.msg", "version 1\nconst uint8 BIG = 256\n", 2, "out of range for uint8")
        self.expect_error("Bad.msg", "version 1\nuint8 a b c\n", 2, "cannot parse")
        self.expect_error("Bad.msg", "version 1\nBad self\n", 2, "nests 'Bad' in itself")
        self.expect_error("Bad.msg", "version 1\nuint8 class\n", 2, "C++ keyword")


if __name__ == "__main__":
    if "--cxx" in sys.argv:
        i = sys.argv.index("--cxx")
        CXX = sys.argv[i + 1]
        del sys.argv[i:i + 2]
    unittest.main(verbosity=2)
