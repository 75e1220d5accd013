#!/usr/bin/python3
"""Translates idl/skyarm.idl into ROS 2 message definitions ("ros2msg") for MCAP schemas.

Run by CMake at build time (common/mcap/CMakeLists.txt, tools/mcap/CMakeLists.txt) so the
schemas in a recording never drift from the IDL the components were built from:

  idl_to_ros2msg.py --schemas-cpp OUT.cpp IDL   C++ table for skyarm::mcap::schema_for()
  idl_to_ros2msg.py --export-cpp OUT.cpp IDL    C++ field visitors for `skyarm export`
                                                (Fast DDS generated types; DDS builds only)
  idl_to_ros2msg.py --fill-cpp OUT.cpp IDL      C++ fillers setting every field (test fixtures)
  idl_to_ros2msg.py --print TYPE IDL            one schema's text, for inspection

The IDL subset understood is what SkyArm uses: nested modules, const, enum, struct; members of
the basic types, string / string<N>, sequence<T> / sequence<T, N>, fixed arrays T name[N],
nested structs and enums; // and /* */ comments; @annotations are ignored. Anything else is an
error naming the file and line (exit 2), never a silently wrong schema.

Mapping (ROS 2 .msg, as rosbag2 writes it and Foxglove/Lichtblick and PlotJuggler parse it):
  boolean->bool  octet->byte  char->char  int8/uint8..int64/uint64 as named
  short->int16  unsigned short->uint16  long->int32  unsigned long->uint32
  long long->int64  unsigned long long->uint64  float->float32  double->float64
  string<N> -> string<=N    sequence<T, N> -> T[<=N]    sequence<T> -> T[]    T x[N] -> T[N]
  (`skyarm export` spreads a sequence of plain structs over one sequence per field, "terms.omega")
  enum E -> uint32, with E's enumerators as uint32 constants in the message that uses it
  struct skyarm::msg::S -> field type "skyarm/S"; the schema of a type is its own definition
  followed by every nested type as "====...\\nMSG: skyarm/S\\n<definition>" (depth first).
The CDR wire layout of these definitions is the one Fast DDS writes for the IDL (an enum is a
4-byte unsigned integer in CDR, a bounded string or sequence is laid out like an unbounded one).
Schema names are "skyarm/msg/<Type>".
"""
import argparse
import re
import sys

BASIC = {
    "boolean": "bool", "octet": "byte", "char": "char",
    "int8": "int8", "uint8": "uint8", "int16": "int16", "uint16": "uint16",
    "int32": "int32", "uint32": "uint32", "int64": "int64", "uint64": "uint64",
    "short": "int16", "unsigned short": "uint16", "long": "int32", "unsigned long": "uint32",
    "long long": "int64", "unsigned long long": "uint64", "float": "float32", "double": "float64",
    "string": "string",
}
# C++ formatting class for the export visitors.
CPP_KIND = {
    "bool": "bool", "byte": "uint", "char": "uint", "int8": "int", "uint8": "uint", "int16": "int",
    "uint16": "uint", "int32": "int", "uint32": "uint", "int64": "int", "uint64": "uint",
    "float32": "float", "float64": "float", "string": "string",
}


class IdlError(Exception):
    pass


class Type:
    """kind: basic | string | enum | struct; seq: None | ('seq', bound or None) | ('array', n)."""

    def __init__(self, kind, name, bound=None):
        self.kind, self.name, self.bound = kind, name, bound


class Member:
    def __init__(self, typ, seq, name, comment):
        self.typ, self.seq, self.name, self.comment = typ, seq, name, comment


class Struct:
    def __init__(self, scope, name, comment):
        self.scope, self.name, self.comment, self.members = scope, name, comment, []

    @property
    def full(self):
        return "::".join(self.scope + [self.name])


class Enum:
    def __init__(self, scope, name):
        self.scope, self.name, self.values = scope, name, []

    @property
    def full(self):
        return "::".join(self.scope + [self.name])


def tokenize(text, path):
    """Tokens as (text, line, comment-on-that-line) with comments stripped."""
    tokens = []
    comments = {}
    i, line, n = 0, 1, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
        elif c.isspace():
            i += 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            comments.setdefault(line, []).append(text[i + 2:j].strip())
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            if j < 0:
                raise IdlError(f"{path}:{line}: unterminated /* comment")
            line += text.count("\n", i, j)
            i = j + 2
        elif c == "@":  # annotation: @name or @name(...)
            m = re.compile(r"@[A-Za-z_][A-Za-z0-9_:]*").match(text, i)
            i = m.end()
            if i < n and text[i] == "(":
                depth = 0
                while i < n:
                    if text[i] == "(":
                        depth += 1
                    elif text[i] == ")":
                        depth -= 1
                        if depth == 0:
                            i += 1
                            break
                    elif text[i] == "\n":
                        line += 1
                    i += 1
        elif c.isalpha() or c == "_":
            m = re.compile(r"[A-Za-z_][A-Za-z0-9_]*").match(text, i)
            tokens.append((m.group(0), line))
            i = m.end()
        elif c.isdigit():
            m = re.compile(r"0[xX][0-9A-Fa-f]+|\d+(\.\d*)?([eE][-+]?\d+)?").match(text, i)
            tokens.append((m.group(0), line))
            i = m.end()
        elif text.startswith("::", i):
            tokens.append(("::", line))
            i += 2
        elif c == '"':
            j = text.find('"', i + 1)
            if j < 0:
                raise IdlError(f"{path}:{line}: unterminated string literal")
            tokens.append((text[i:j + 1], line))
            i = j + 1
        else:
            tokens.append((c, line))
            i += 1
    return tokens, comments


class Parser:
    def __init__(self, path):
        self.path = path
        with open(path, encoding="utf-8") as f:
            self.tokens, self.comments = tokenize(f.read(), path)
        self.i = 0
        self.structs = []      # in declaration order
        self.enums = {}        # full name -> Enum
        self.by_name = {}      # full name -> Struct

    def error(self, msg):
        line = self.tokens[min(self.i, len(self.tokens) - 1)][1] if self.tokens else 0
        return IdlError(f"{self.path}:{line}: {msg}")

    def peek(self, k=0):
        j = self.i + k
        return self.tokens[j][0] if j < len(self.tokens) else None

    def take(self, expected=None):
        if self.i >= len(self.tokens):
            raise self.error(f"unexpected end of file (expected {expected or 'more'})")
        tok = self.tokens[self.i][0]
        if expected is not None and tok != expected:
            raise self.error(f"expected '{expected}', found '{tok}'")
        self.i += 1
        return tok

    def line_comment(self):
        line = self.tokens[self.i - 1][1]
        return " ".join(self.comments.get(line, []))

    def parse(self):
        self.definitions([])
        if self.i != len(self.tokens):
            raise self.error(f"unexpected '{self.peek()}'")
        return self

    def definitions(self, scope):
        while self.peek() is not None and self.peek() != "}":
            tok = self.peek()
            if tok == "module":
                self.take()
                name = self.take()
                self.take("{")
                self.definitions(scope + [name])
                self.take("}")
                self.take(";")
            elif tok == "const":
                while self.take() != ";":
                    pass
            elif tok == "struct":
                self.struct(scope)
            elif tok == "enum":
                self.enum(scope)
            elif tok in ("typedef", "union", "bitmask", "bitset", "interface", "exception"):
                raise self.error(f"'{tok}' is not supported by idl_to_ros2msg.py")
            else:
                raise self.error(f"unexpected '{tok}'")

    def enum(self, scope):
        self.take("enum")
        e = Enum(scope, self.take())
        self.take("{")
        value = 0
        while self.peek() != "}":
            name = self.take()
            if self.peek() == "=":
                raise self.error("explicit enumerator values are not supported")
            e.values.append((name, value))
            value += 1
            if self.peek() == ",":
                self.take()
        self.take("}")
        self.take(";")
        self.enums[e.full] = e

    def resolve(self, name, scope):
        for k in range(len(scope), -1, -1):
            full = "::".join(scope[:k] + [name]) if not name.startswith("::") else name[2:]
            if full in self.by_name:
                return Type("struct", full)
            if full in self.enums:
                return Type("enum", full)
        raise self.error(f"unknown type '{name}'")

    def type_spec(self, scope):
        tok = self.take()
        if tok == "sequence":
            self.take("<")
            elem = self.type_spec(scope)
            bound = None
            if self.peek() == ",":
                self.take()
                bound = int(self.take(), 0)
            self.take(">")
            if isinstance(elem, tuple):
                raise self.error("sequences of sequences are not supported")
            return (elem, ("seq", bound))
        if tok in ("string", "wstring"):
            if tok == "wstring":
                raise self.error("wstring is not supported")
            bound = None
            if self.peek() == "<":
                self.take()
                bound = int(self.take(), 0)
                self.take(">")
            return Type("string", "string", bound)
        if tok == "unsigned":
            nxt = self.take()
            if nxt == "long" and self.peek() == "long":
                self.take()
                return Type("basic", "unsigned long long")
            return Type("basic", "unsigned " + nxt)
        if tok == "long" and self.peek() == "long":
            self.take()
            return Type("basic", "long long")
        if tok in BASIC:
            return Type("basic", tok)
        name = tok
        while self.peek() == "::":
            self.take()
            name += "::" + self.take()
        return self.resolve(name, scope)

    def struct(self, scope):
        self.take("struct")
        s = Struct(scope, self.take(), "")
        self.take("{")
        while self.peek() != "}":
            spec = self.type_spec(scope)
            typ, seq = spec if isinstance(spec, tuple) else (spec, None)
            name = self.take()
            if self.peek() == "[":
                if seq is not None:
                    raise self.error("arrays of sequences are not supported")
                self.take("[")
                seq = ("array", int(self.take(), 0))
                self.take("]")
            self.take(";")
            if typ.kind == "basic" and typ.name not in BASIC:
                raise self.error(f"unknown basic type '{typ.name}'")
            s.members.append(Member(typ, seq, name, self.line_comment()))
        self.take("}")
        self.take(";")
        self.structs.append(s)
        self.by_name[s.full] = s


def ros_type_name(full):
    """skyarm::msg::SampleHeader -> skyarm/SampleHeader (field types and MSG: lines)."""
    parts = full.split("::")
    return parts[0] + "/" + parts[-1]


def schema_name(full):
    """skyarm::msg::PlantState -> skyarm/msg/PlantState (the MCAP schema name)."""
    parts = full.split("::")
    if len(parts) == 1:
        return parts[0]
    if len(parts) >= 3 and parts[-2] == "msg":
        return "/".join(parts)
    return parts[0] + "/msg/" + parts[-1]


def member_type_text(m):
    t = m.typ
    if t.kind == "basic":
        base = BASIC[t.name]
    elif t.kind == "string":
        base = "string" if t.bound is None else f"string<={t.bound}"
    elif t.kind == "enum":
        base = "uint32"
    else:
        base = ros_type_name(t.name)
    if m.seq is None:
        return base
    kind, n = m.seq
    if kind == "array":
        return f"{base}[{n}]"
    return f"{base}[]" if n is None else f"{base}[<={n}]"


def definition_text(p, s):
    lines = [f"# {s.full} (generated from idl/skyarm.idl by tools/mcap/idl_to_ros2msg.py)"]
    enums_done = set()
    for m in s.members:
        if m.typ.kind == "enum" and m.typ.name not in enums_done:
            enums_done.add(m.typ.name)
            e = p.enums[m.typ.name]
            lines.append(f"# {e.full} (enum, uint32 on the wire)")
            for name, value in e.values:
                lines.append(f"uint32 {name}={value}")
    for m in s.members:
        text = f"{member_type_text(m)} {m.name}"
        if m.comment:
            text += "  # " + m.comment.replace("\n", " ")
        lines.append(text)
    return "\n".join(lines) + "\n"


def dependencies(p, s, out):
    for m in s.members:
        if m.typ.kind == "struct":
            dep = p.by_name[m.typ.name]
            if dep.full not in [d.full for d in out]:
                out.append(dep)
                dependencies(p, dep, out)
    return out


def schema_text(p, s):
    text = definition_text(p, s)
    for dep in dependencies(p, s, []):
        text += "=" * 80 + "\n" + f"MSG: {ros_type_name(dep.full)}\n" + definition_text(p, dep)
    return text


def cpp_string(text):
    out = []
    for line in text.splitlines(True):
        esc = line.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        out.append(f'    "{esc}"')
    return "\n".join(out) if out else '    ""'


def gen_schemas_cpp(p):
    rows = []
    for s in p.structs:
        rows.append(f'  {{"{s.full}", "{schema_name(s.full)}", "ros2msg",\n{cpp_string(schema_text(p, s))}}},')
    return f"""// Generated by tools/mcap/idl_to_ros2msg.py from idl/skyarm.idl. Do not edit.
#include "common/mcap/schemas.h"

namespace skyarm::mcap {{
namespace {{
struct Row {{
  const char* dds_name;
  const char* name;
  const char* encoding;
  const char* data;
}};
const Row kRows[] = {{
{chr(10).join(rows)}
}};
}}  // namespace

const std::vector<MessageSchema>& all_schemas() {{
  static const std::vector<MessageSchema> schemas = [] {{
    std::vector<MessageSchema> v;
    for (const Row& r : kRows) v.push_back(MessageSchema{{r.dds_name, r.name, r.encoding, r.data}});
    return v;
  }}();
  return schemas;
}}

}}  // namespace skyarm::mcap
"""


def cell_of(t):
    """The FieldSink method and the C++ conversion (a format string over {v}) of a plain type."""
    if t.kind == "enum":
        kind, conv = "uint", "static_cast<std::uint64_t>({v})"
    elif t.kind == "string":
        kind, conv = "string", "to_std_string({v})"
    else:
        kind = CPP_KIND[BASIC[t.name]]
        conv = {
            "bool": "static_cast<bool>({v})", "int": "static_cast<std::int64_t>({v})",
            "uint": "static_cast<std::uint64_t>({v})", "float": "static_cast<double>({v})",
            "string": "to_std_string({v})"}[kind]
    method = {"bool": "bool_", "int": "int_", "float": "float_", "uint": "uint", "string": "string"}[kind]
    return method, conv


def gen_export_cpp(p):
    """Field visitors over the fastddsgen C++ types, for the CSV export."""
    funcs = []
    decls = []
    for s in p.structs:
        cpp = "::" + s.full
        fn = "visit_" + s.full.replace("::", "_")
        decls.append(f"void {fn}(const {cpp}& m, const std::string& prefix, FieldSink& sink);")
        body = []
        for m in s.members:
            col = f'prefix + "{m.name}"'
            t = m.typ
            if t.kind == "struct":
                sub = "visit_" + t.name.replace("::", "_")
                if m.seq is not None:
                    # A sequence of structs of plain fields: one sequence per field, named
                    # "<member>.<field>" (the exporter spreads each over _0 .. _(n-1)).
                    element = next(e for e in p.structs if e.full == t.name)
                    for f in element.members:
                        if f.typ.kind == "struct" or f.seq is not None:
                            raise IdlError(f"{p.path}: {s.full}.{m.name}: a sequence of structs is exported only "
                                           f"when their fields are plain ({element.full}.{f.name} is not)")
                        method, conv = cell_of(f.typ)
                        body.append(f"  {{\n    std::vector<Cell> cells;\n"
                                    f"    for (const auto& e : m.{m.name}()) cells.push_back(Cell::{method}({conv.format(v='e.' + f.name + '()')}));\n"
                                    f'    sink.sequence({col} + ".{f.name}", cells);\n  }}')
                    continue
                body.append(f'  {sub}(m.{m.name}(), {col} + ".", sink);')
                continue
            method, conv = cell_of(t)
            if m.seq is None:
                body.append(f"  sink.{method}({col}, {conv.format(v='m.' + m.name + '()')});")
            else:
                body.append(f"  {{\n    std::vector<Cell> cells;\n"
                            f"    for (const auto& e : m.{m.name}()) cells.push_back(Cell::{method}({conv.format(v='e')}));\n"
                            f"    sink.sequence({col}, cells);\n  }}")
        funcs.append(f"void {fn}(const {cpp}& m, const std::string& prefix, FieldSink& sink) {{\n"
                     + "\n".join(body) + "\n}")
    entries = []
    for s in p.structs:
        cpp = "::" + s.full
        fn = "visit_" + s.full.replace("::", "_")
        entries.append(f"""  {{"{schema_name(s.full)}", "{s.full}",
   [](const std::string& bytes, FieldSink& sink) {{
     {cpp} value;
     {cpp}PubSubType type;
     if (!deserialize_payload(type, bytes, &value)) return false;
     {fn}(value, "", sink);
     return true;
   }}}},""")
    return f"""// Generated by tools/mcap/idl_to_ros2msg.py from idl/skyarm.idl. Do not edit.
#include "tools/mcap/decode.h"

#include <fastdds/rtps/common/SerializedPayload.h>

#include "idl/skyarm.h"
#include "idl/skyarmPubSubTypes.h"

namespace skyarm::mcap::tools {{
namespace {{

template <typename S>
std::string to_std_string(const S& s) {{ return std::string(s.c_str()); }}

template <typename PubSubType>
bool deserialize_payload(PubSubType& type, const std::string& bytes, void* value) {{
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  if (!bytes.empty()) std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  try {{
    return type.deserialize(&payload, value);
  }} catch (const std::exception&) {{
    return false;  // fastcdr's exceptions other than NotEnoughMemory (bad parameters)
  }}
}}

{chr(10).join(decls)}

{chr(10).join(funcs)}

}}  // namespace

const std::vector<Decoder>& decoders() {{
  static const std::vector<Decoder> table = {{
{chr(10).join(entries)}
  }};
  return table;
}}

}}  // namespace skyarm::mcap::tools
"""


def gen_fill_cpp(p):
    """Deterministic fillers for every type (test fixtures): every field set from a Filler."""
    funcs, decls, entries = [], [], []
    for s in p.structs:
        cpp = "::" + s.full
        decls.append(f"void fill({cpp}& m, Filler& f);")
        body = []
        for m in s.members:
            t = m.typ
            if t.kind == "struct":
                if m.seq is None:
                    body.append(f"  fill(m.{m.name}(), f);")
                elif m.seq[0] == "array":
                    body.append(f"  for (auto& e : m.{m.name}()) fill(e, f);")
                else:
                    bound = m.seq[1] if m.seq[1] is not None else 8
                    body.append(f"  m.{m.name}().clear();\n"
                                f"  for (std::size_t i = 0, n = f.length({bound}); i < n; ++i) {{\n"
                                f"    ::{t.name} e;\n    fill(e, f);\n    m.{m.name}().push_back(e);\n  }}")
                continue
            if t.kind == "enum":
                n = len(p.enums[t.name].values)
                elem_t = "::" + t.name
                val = f"static_cast<{elem_t}>(f.enumerator({n}))"
            elif t.kind == "string":
                elem_t = "std::string"
                val = f"f.text({t.bound if t.bound is not None else 32})"
            else:
                elem_t = {"bool": "bool", "byte": "std::uint8_t", "char": "char", "int8": "std::int8_t",
                          "uint8": "std::uint8_t", "int16": "std::int16_t", "uint16": "std::uint16_t",
                          "int32": "std::int32_t", "uint32": "std::uint32_t", "int64": "std::int64_t",
                          "uint64": "std::uint64_t", "float32": "float", "float64": "double"}[BASIC[t.name]]
                val = f"f.value<{elem_t}>()"
            if m.seq is None:
                body.append(f"  m.{m.name}() = {val};")
            elif m.seq[0] == "array":
                body.append(f"  for (auto& e : m.{m.name}()) e = {val};")
            else:
                bound = m.seq[1] if m.seq[1] is not None else 8
                body.append(f"  m.{m.name}().clear();\n"
                            f"  for (std::size_t i = 0, n = f.length({bound}); i < n; ++i) m.{m.name}().push_back({val});")
        funcs.append(f"void fill({cpp}& m, Filler& f) {{\n" + "\n".join(body) + "\n}")
        entries.append(f"""  {{"{schema_name(s.full)}", [](Filler& f) {{
     {cpp} value;
     fill(value, f);
     {cpp}PubSubType type;
     return serialize_payload(type, &value);
   }}}},""")
    return f"""// Generated by tools/mcap/idl_to_ros2msg.py from idl/skyarm.idl. Do not edit.
#include "tools/mcap/fill.h"

#include <fastdds/rtps/common/SerializedPayload.h>

#include "idl/skyarm.h"
#include "idl/skyarmPubSubTypes.h"

namespace skyarm::mcap::tools {{
namespace {{

template <typename PubSubType>
std::string serialize_payload(PubSubType& type, void* value) {{
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(value)());
  if (!type.serialize(value, &payload)) return std::string();
  return std::string(reinterpret_cast<const char*>(payload.data), payload.length);
}}

{chr(10).join(decls)}

{chr(10).join(funcs)}

}}  // namespace

const std::vector<FilledType>& filled_types() {{
  static const std::vector<FilledType> table = {{
{chr(10).join(entries)}
  }};
  return table;
}}

}}  // namespace skyarm::mcap::tools
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--schemas-cpp", metavar="OUT")
    g.add_argument("--export-cpp", metavar="OUT")
    g.add_argument("--fill-cpp", metavar="OUT")
    g.add_argument("--print", metavar="TYPE", help="e.g. PlantState or skyarm::msg::PlantState")
    ap.add_argument("idl")
    args = ap.parse_args()
    try:
        p = Parser(args.idl).parse()
        if args.print:
            matches = [s for s in p.structs if s.full == args.print or s.name == args.print
                       or schema_name(s.full) == args.print]
            if not matches:
                raise IdlError(f"{args.idl}: no struct named {args.print}")
            sys.stdout.write(schema_text(p, matches[0]))
            return 0
        if args.schemas_cpp:
            out, text = args.schemas_cpp, gen_schemas_cpp(p)
        elif args.export_cpp:
            out, text = args.export_cpp, gen_export_cpp(p)
        else:
            out, text = args.fill_cpp, gen_fill_cpp(p)
        import os
        os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
        with open(out, "w", encoding="utf-8") as f:
            f.write(text)
        return 0
    except (IdlError, OSError, ValueError) as e:
        sys.stderr.write(f"idl_to_ros2msg.py: {e}\n")
        return 2


if __name__ == "__main__":
    sys.exit(main())
