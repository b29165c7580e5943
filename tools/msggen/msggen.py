#!/usr/bin/env python3
"""msggen: .msg definitions -> POD C++ headers for tofpipe::msgs (Python 3 stdlib only).

Format of one file `msgs/<TypeName>.msg` (the type is named after the file):

    # comment lines; a trailing "# ..." on a field documents it (units in brackets)
    version 1                                  # required, once, a positive integer
    const uint32 MAX_RETURNS = 4               # integer/float constant -> static constexpr
    const uint32 MAX_PIXELS = Limits.MAX_WIDTH * Limits.MAX_HEIGHT
    Header header                              # nested message type
    float32 base_frequency_hz                  # scalar field
    float32[MAX_HARMONICS * MAX_PIXELS] re     # fixed array, size is a constant expression
    char[64] frame_id                          # fixed, NUL-padded string

Primitive types: bool char int8 int16 int32 int64 uint8 uint16 uint32 uint64 float32 float64.
Array sizes: integer expressions of literals, this file's constants and `Type.CONSTANT`, with
+ - * / ( ). Layout: natural alignment (each field aligned to its element's alignment, the struct
padded to its largest alignment); the generated header static_asserts every offset, sizeof and
alignof, standard layout and trivial copyability.

Layout hash: FNV-1a 64 over "name:version;" + one "field:type:count:offset;" per field (a nested
type's type string embeds its own hash) + "size:N;align:N". Any change of a field's name, type,
array size or position changes it.

Usage: msggen.py --out <dir> <file.msg>...   writes <dir>/tofpipe/msgs/<snake_name>.hpp per
type plus registry.hpp and all.hpp. Errors print "<file>:<line>: error: ..." and exit 1.
"""

import argparse
import os
import re
import sys

PRIMITIVES = {
    # name: (C++ type, size, alignment, is_integer)
    "bool": ("bool", 1, 1, False),
    "char": ("char", 1, 1, False),
    "int8": ("std::int8_t", 1, 1, True),
    "int16": ("std::int16_t", 2, 2, True),
    "int32": ("std::int32_t", 4, 4, True),
    "int64": ("std::int64_t", 8, 8, True),
    "uint8": ("std::uint8_t", 1, 1, True),
    "uint16": ("std::uint16_t", 2, 2, True),
    "uint32": ("std::uint32_t", 4, 4, True),
    "uint64": ("std::uint64_t", 8, 8, True),
    "float32": ("float", 4, 4, False),
    "float64": ("double", 8, 8, False),
}
INT_RANGES = {
    "int8": (-(2**7), 2**7 - 1), "int16": (-(2**15), 2**15 - 1),
    "int32": (-(2**31), 2**31 - 1), "int64": (-(2**63), 2**63 - 1),
    "uint8": (0, 2**8 - 1), "uint16": (0, 2**16 - 1),
    "uint32": (0, 2**32 - 1), "uint64": (0, 2**64 - 1),
}
# Keep any single message below this: the largest RouDi mempool (config/roudi.toml) must hold it.
MAX_MESSAGE_BYTES = 64 * 1024 * 1024

TYPE_NAME_RE = re.compile(r"^[A-Z][A-Za-z0-9]*$")
FIELD_NAME_RE = re.compile(r"^[a-z][a-z0-9_]*$")
CONST_NAME_RE = re.compile(r"^[A-Z][A-Z0-9_]*$")
CPP_KEYWORDS = {
    "alignas", "alignof", "and", "asm", "auto", "bool", "break", "case", "catch", "char",
    "class", "const", "constexpr", "continue", "default", "delete", "do", "double", "else",
    "enum", "explicit", "export", "extern", "false", "float", "for", "friend", "goto", "if",
    "inline", "int", "long", "mutable", "namespace", "new", "not", "operator", "or", "private",
    "protected", "public", "register", "return", "short", "signed", "sizeof", "static",
    "struct", "switch", "template", "this", "throw", "true", "try", "typedef", "typename",
    "union", "unsigned", "using", "virtual", "void", "volatile", "while", "xor",
}


class MsgError(Exception):
    def __init__(self, path, line, text):
        super().__init__(f"{path}:{line}: error: {text}")


class Const:
    def __init__(self, name, type_name, value, comment, line):
        self.name, self.type_name, self.value, self.comment, self.line = (
            name, type_name, value, comment, line)


class Field:
    def __init__(self, name, type_name, count, is_array, comment, line):
        self.name, self.type_name, self.count, self.is_array = name, type_name, count, is_array
        self.comment, self.line = comment, line
        self.offset = 0


class MsgType:
    def __init__(self, name, path):
        self.name, self.path = name, path
        self.version = None
        self.consts = []
        self.fields = []
        self.raw_fields = []  # (line, type, size_expr or None, name, comment)
        self.size = 0
        self.align = 1
        self.hash = 0
        self.doc = []

    @property
    def header_name(self):
        return snake(self.name) + ".hpp"


def snake(name):
    return re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", name).lower()


def fnv1a64(text):
    h = 0xCBF29CE484222325
    for b in text.encode("utf-8"):
        h ^= b
        h = (h * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def split_comment(text):
    if "#" in text:
        code, comment = text.split("#", 1)
        return code.strip(), comment.strip()
    return text.strip(), ""


TOKEN_RE = re.compile(r"\s*(?:(\d+\.\d*(?:[eE][-+]?\d+)?|\d+[eE][-+]?\d+)|(\d+)|"
                      r"([A-Z][A-Za-z0-9]*\.[A-Z][A-Z0-9_]*|[A-Za-z_][A-Za-z0-9_]*)|(.))")


def eval_expr(expr, lookup, path, line, allow_float):
    """Evaluates + - * / ( ) over literals and constants. Integer division must be exact."""
    tokens = []
    for m in TOKEN_RE.finditer(expr):
        if m.group(1):
            if not allow_float:
                raise MsgError(path, line, f"non-integer literal '{m.group(1)}' in '{expr}'")
            tokens.append(("num", float(m.group(1))))
        elif m.group(2):
            tokens.append(("num", int(m.group(2))))
        elif m.group(3):
            tokens.append(("num", lookup(m.group(3))))
        elif m.group(4) and m.group(4).strip():
            if m.group(4) not in "+-*/()":
                raise MsgError(path, line, f"unexpected character '{m.group(4)}' in '{expr}'")
            tokens.append(("op", m.group(4)))
    pos = 0

    def peek():
        return tokens[pos] if pos < len(tokens) else ("end", None)

    def take():
        nonlocal pos
        pos += 1
        return tokens[pos - 1]

    def atom():
        kind, value = take() if pos < len(tokens) else ("end", None)
        if kind == "num":
            return value
        if kind == "op" and value == "(":
            v = addsub()
            if take() != ("op", ")") if pos < len(tokens) else True:
                raise MsgError(path, line, f"missing ')' in '{expr}'")
            return v
        if kind == "op" and value == "-":
            return -atom()
        raise MsgError(path, line, f"malformed expression '{expr}'")

    def muldiv():
        v = atom()
        while peek() in (("op", "*"), ("op", "/")):
            op = take()[1]
            rhs = atom()
            if op == "*":
                v = v * rhs
            else:
                if rhs == 0:
                    raise MsgError(path, line, f"division by zero in '{expr}'")
                if isinstance(v, int) and isinstance(rhs, int):
                    if v % rhs:
                        raise MsgError(path, line, f"inexact integer division in '{expr}'")
                    v = v // rhs
                else:
                    v = v / rhs
        return v

    def addsub():
        v = muldiv()
        while peek() in (("op", "+"), ("op", "-")):
            op = take()[1]
            rhs = muldiv()
            v = v + rhs if op == "+" else v - rhs
        return v

    if not tokens:
        raise MsgError(path, line, "empty expression")
    value = addsub()
    if pos != len(tokens):
        raise MsgError(path, line, f"malformed expression '{expr}'")
    return value


FIELD_RE = re.compile(r"^([A-Za-z][A-Za-z0-9]*)\s*(?:\[([^\]]*)\])?\s+(\S+)$")
CONST_RE = re.compile(r"^const\s+(\S+)\s+(\S+)\s*=\s*(.+)$")
VERSION_RE = re.compile(r"^version\s+(\S+)$")


def parse_file(path):
    base = os.path.basename(path)
    if not base.endswith(".msg"):
        raise MsgError(path, 0, "message files must end in .msg")
    name = base[:-4]
    if not TYPE_NAME_RE.match(name):
        raise MsgError(path, 0, f"message type name '{name}' must be CamelCase ([A-Z][A-Za-z0-9]*)")
    msg = MsgType(name, path)
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise MsgError(path, 0, f"cannot read: {e.strerror}")
    seen = {}
    in_doc = True
    for number, raw in enumerate(lines, start=1):
        stripped = raw.strip()
        if not stripped:
            in_doc = False
            continue
        if stripped.startswith("#"):
            if in_doc:
                msg.doc.append(stripped[1:].strip())
            continue
        in_doc = False
        code, comment = split_comment(stripped)
        m = VERSION_RE.match(code)
        if m:
            if msg.version is not None:
                raise MsgError(path, number, "duplicate 'version' line")
            if not m.group(1).isdigit() or int(m.group(1)) < 1 or int(m.group(1)) >= 2**32:
                raise MsgError(path, number, f"version must be a positive integer, got '{m.group(1)}'")
            msg.version = int(m.group(1))
            continue
        m = CONST_RE.match(code)
        if m:
            ctype, cname, cexpr = m.groups()
            if ctype not in PRIMITIVES or ctype in ("char",):
                raise MsgError(path, number, f"unknown constant type '{ctype}' (integer, float32/64 or bool)")
            if not CONST_NAME_RE.match(cname):
                raise MsgError(path, number, f"constant name '{cname}' must be UPPER_CASE")
            if cname in seen:
                raise MsgError(path, number, f"duplicate name '{cname}' (first defined on line {seen[cname]})")
            seen[cname] = number
            msg.consts.append(Const(cname, ctype, cexpr.strip(), comment, number))
            continue
        m = FIELD_RE.match(code)
        if not m:
            raise MsgError(path, number, f"cannot parse '{code}' (expected 'type name', "
                           "'type[size] name', 'const type NAME = value' or 'version N')")
        ftype, fsize, fname = m.groups()
        if not FIELD_NAME_RE.match(fname):
            raise MsgError(path, number, f"field name '{fname}' must be snake_case ([a-z][a-z0-9_]*)")
        if fname in CPP_KEYWORDS:
            raise MsgError(path, number, f"field name '{fname}' is a C++ keyword")
        if fname in seen:
            raise MsgError(path, number, f"duplicate field '{fname}' (first defined on line {seen[fname]})")
        seen[fname] = number
        if ftype == "char" and fsize is None:
            raise MsgError(path, number, f"'char {fname}' must be a fixed string 'char[N] {fname}'")
        msg.raw_fields.append((number, ftype, fsize, fname, comment))
    if msg.version is None:
        raise MsgError(path, 1, "missing 'version N' line")
    return msg


def resolve(msgs):
    """Evaluates constants and array sizes, checks types, orders by dependency, lays out."""
    by_name = {}
    for m in msgs:
        if m.name in by_name:
            raise MsgError(m.path, 0, f"message type '{m.name}' also defined in {by_name[m.name].path}")
        by_name[m.name] = m

    const_values = {}  # (type, name) -> value
    evaluating = set()

    def const_value(msg, cname, path, line):
        key = (msg.name, cname)
        if key in const_values:
            return const_values[key]
        c = next((c for c in msg.consts if c.name == cname), None)
        if c is None:
            raise MsgError(path, line, f"unknown constant '{cname}'" +
                           ("" if msg.path == path else f" in {msg.name}"))
        if key in evaluating:
            raise MsgError(msg.path, c.line, f"constant '{cname}' depends on itself")
        evaluating.add(key)
        is_int = PRIMITIVES[c.type_name][3]
        if c.type_name == "bool":
            if c.value not in ("true", "false"):
                raise MsgError(msg.path, c.line, f"bool constant '{cname}' must be true or false")
            value = c.value == "true"
        else:
            value = eval_expr(c.value, lambda tok: lookup(msg, tok, msg.path, c.line),
                              msg.path, c.line, allow_float=not is_int)
            if is_int:
                lo, hi = INT_RANGES[c.type_name]
                if not isinstance(value, int) or not lo <= value <= hi:
                    raise MsgError(msg.path, c.line,
                                   f"constant '{cname}' = {value} out of range for {c.type_name}")
            else:
                value = float(value)
        evaluating.discard(key)
        const_values[key] = value
        return value

    def lookup(msg, token, path, line):
        if "." in token:
            tname, cname = token.split(".", 1)
            if tname not in by_name:
                raise MsgError(path, line, f"unknown message type '{tname}' in '{token}'")
            return const_value(by_name[tname], cname, path, line)
        if not CONST_NAME_RE.match(token):
            raise MsgError(path, line, f"'{token}' is not a constant (constants are UPPER_CASE)")
        return const_value(msg, token, path, line)

    for m in msgs:
        for c in m.consts:
            c.value_resolved = const_value(m, c.name, m.path, c.line)
        for line, ftype, fsize, fname, comment in m.raw_fields:
            if ftype not in PRIMITIVES and ftype not in by_name:
                raise MsgError(m.path, line, f"unknown type '{ftype}' of field '{fname}'")
            if ftype == m.name:
                raise MsgError(m.path, line, f"field '{fname}' nests '{ftype}' in itself")
            count, is_array = 1, False
            if fsize is not None:
                is_array = True
                if not fsize.strip():
                    raise MsgError(m.path, line, f"array '{fname}' needs a fixed size (no unbounded arrays)")
                count = eval_expr(fsize, lambda tok: lookup(m, tok, m.path, line),
                                  m.path, line, allow_float=False)
                if not isinstance(count, int) or count < 1:
                    raise MsgError(m.path, line, f"array size of '{fname}' must be a positive integer, got {count}")
            m.fields.append(Field(fname, ftype, count, is_array, comment, line))

    ordered, state = [], {}

    def visit(m, chain):
        if state.get(m.name) == "done":
            return
        if state.get(m.name) == "visiting":
            raise MsgError(m.path, 0, "nesting cycle: " + " -> ".join(chain + [m.name]))
        state[m.name] = "visiting"
        for f in m.fields:
            if f.type_name in by_name:
                visit(by_name[f.type_name], chain + [m.name])
        state[m.name] = "done"
        ordered.append(m)

    for m in sorted(msgs, key=lambda m: m.name):
        visit(m, [])

    for m in ordered:
        offset, align = 0, 1
        parts = [f"{m.name}:{m.version};"]
        for f in m.fields:
            if f.type_name in PRIMITIVES:
                _, esize, ealign, _ = PRIMITIVES[f.type_name]
                tstr = f.type_name
            else:
                nested = by_name[f.type_name]
                esize, ealign = nested.size, nested.align
                tstr = f"{nested.name}@{nested.hash:016x}"
            offset = (offset + ealign - 1) // ealign * ealign
            f.offset = offset
            offset += esize * f.count
            align = max(align, ealign)
            parts.append(f"{f.name}:{tstr}:{f.count if f.is_array else 0}:{f.offset};")
        size = (offset + align - 1) // align * align if m.fields else 0
        m.size, m.align = size, align
        parts.append(f"size:{size};align:{align}")
        m.hash = fnv1a64("".join(parts))
        if size > MAX_MESSAGE_BYTES:
            raise MsgError(m.path, 0, f"{m.name} is {size} bytes, above the {MAX_MESSAGE_BYTES}-byte limit")
    return ordered, by_name


def cpp_literal(c):
    v = c.value_resolved
    if c.type_name == "bool":
        return "true" if v else "false"
    if c.type_name == "float32":
        return repr(float(v)) + "f"
    if c.type_name == "float64":
        return repr(float(v))
    if c.type_name.startswith("uint"):
        return f"{v}u" if c.type_name != "uint64" else f"{v}ull"
    if c.type_name == "int64":
        return f"{v}ll" if v != -(2**63) else "(-9223372036854775807ll - 1)"
    return str(v)


def rel_source(path):
    return os.path.basename(path)


def emit_header(m, by_name):
    out = []
    w = out.append
    w(f"// Generated by tools/msggen/msggen.py from msgs/{rel_source(m.path)}. Do not edit.")
    for d in m.doc:
        w(f"// {d}".rstrip())
    w("#pragma once")
    w("")
    w("#include <array>")
    w("#include <cstddef>")
    w("#include <cstdint>")
    w("#include <string_view>")
    w("#include <type_traits>")
    deps = sorted({f.type_name for f in m.fields if f.type_name in by_name})
    for d in deps:
        w(f'#include "tofpipe/msgs/{by_name[d].header_name}"')
    w("")
    w("namespace tofpipe::msgs {")
    w("")
    w(f"struct {m.name} {{")
    w(f'  static constexpr std::string_view kName = "{m.name}";')
    w(f"  static constexpr std::uint32_t kVersion = {m.version}u;")
    w(f"  static constexpr std::uint64_t kLayoutHash = 0x{m.hash:016x}ull;")
    for c in m.consts:
        ctype = PRIMITIVES[c.type_name][0]
        comment = f"  // {c.comment}" if c.comment else ""
        w(f"  static constexpr {ctype} {c.name} = {cpp_literal(c)};{comment}")
    if m.fields:
        w("")
    for f in m.fields:
        ctype = PRIMITIVES[f.type_name][0] if f.type_name in PRIMITIVES else f.type_name
        decl = f"std::array<{ctype}, {f.count}>" if f.is_array else ctype
        comment = f"  // {f.comment}" if f.comment else ""
        w(f"  {decl} {f.name};{comment}")
    w("};")
    w("")
    if m.fields:
        w(f"static_assert(std::is_standard_layout_v<{m.name}>, \"{m.name} must be standard-layout\");")
        w(f"static_assert(std::is_trivially_copyable_v<{m.name}>, \"{m.name} must be trivially copyable\");")
        w(f"static_assert(sizeof({m.name}) == {m.size}u, \"{m.name}: generator and compiler disagree on sizeof\");")
        w(f"static_assert(alignof({m.name}) == {m.align}u, \"{m.name}: generator and compiler disagree on alignof\");")
        for f in m.fields:
            w(f"static_assert(offsetof({m.name}, {f.name}) == {f.offset}u, \"{m.name}::{f.name} offset\");")
        w("")
    w("}  // namespace tofpipe::msgs")
    w("")
    return "\n".join(out)


def emit_registry(ordered):
    types = [m for m in ordered if m.fields]
    out = []
    w = out.append
    w("// Generated by tools/msggen/msggen.py. Do not edit.")
    w("// Every message type: name, version, layout hash, sizeof (for `tofpipe topic echo` and the")
    w("// untyped subscriber).")
    w("#pragma once")
    w("")
    w("#include <array>")
    w("#include <cstdint>")
    w("#include <string_view>")
    w("")
    w("namespace tofpipe::msgs {")
    w("")
    w("struct MessageTypeInfo {")
    w("  std::string_view name;")
    w("  std::uint32_t version;")
    w("  std::uint64_t layout_hash;")
    w("  std::uint64_t size;       // sizeof [bytes]")
    w("  std::uint64_t alignment;  // alignof [bytes]")
    w("  bool has_header;          // first field is `Header header` (the common frame header)")
    w("  std::string_view definition_file;  // e.g. \"msgs/RangeFrame.msg\"")
    w("};")
    w("")
    w(f"inline constexpr std::array<MessageTypeInfo, {len(types)}> kMessageTypes{{{{")
    for m in types:
        has_header = bool(m.fields) and m.fields[0].name == "header" and m.fields[0].type_name == "Header" \
            and not m.fields[0].is_array
        w(f'    {{"{m.name}", {m.version}u, 0x{m.hash:016x}ull, {m.size}u, {m.align}u, '
          f'{"true" if has_header else "false"}, "msgs/{rel_source(m.path)}"}},')
    w("}};")
    w("")
    w("/// The registry entry named `name`, or nullptr.")
    w("constexpr const MessageTypeInfo* find_message_type(std::string_view name) noexcept {")
    w("  for (const auto& info : kMessageTypes) {")
    w("    if (info.name == name) return &info;")
    w("  }")
    w("  return nullptr;")
    w("}")
    w("")
    w("}  // namespace tofpipe::msgs")
    w("")
    return "\n".join(out)


def emit_all(ordered):
    lines = ["// Generated by tools/msggen/msggen.py. Do not edit. Every message header.",
             "#pragma once", ""]
    lines += [f'#include "tofpipe/msgs/{m.header_name}"' for m in ordered]
    lines += ['#include "tofpipe/msgs/registry.hpp"', ""]
    return "\n".join(lines)


def write_if_changed(path, text):
    try:
        with open(path, encoding="utf-8") as f:
            if f.read() == text:
                return
    except OSError:
        pass
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, help="output include root")
    parser.add_argument("files", nargs="+", help=".msg files")
    args = parser.parse_args(argv)
    try:
        msgs = [parse_file(p) for p in args.files]
        ordered, by_name = resolve(msgs)
    except MsgError as e:
        print(e, file=sys.stderr)
        return 1
    outdir = os.path.join(args.out, "tofpipe", "msgs")
    os.makedirs(outdir, exist_ok=True)
    for m in ordered:
        write_if_changed(os.path.join(outdir, m.header_name), emit_header(m, by_name))
    write_if_changed(os.path.join(outdir, "registry.hpp"), emit_registry(ordered))
    write_if_changed(os.path.join(outdir, "all.hpp"), emit_all(ordered))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
