#!/usr/bin/python3
"""Generate the field visitors of the IDL types (uvms_fields.hpp) and the embedded IDL text.

One visitor per type, derived from idl/uvms.idl at build time, serves every tool that needs
field access by name (uvms-topic echo, the recorder's CSV export, round-trip tests). The
parser accepts the IDL subset the project uses and rejects anything else, so the IDL stays
within what fastddsgen 2.3 and idlc 0.10 both handle.

It also writes uvms_cyclone.hpp: member-by-member converters between the fastddsgen C++ types
and the idlc C types, and the table the Cyclone backend of dds/ looks types up in. The idlc C
names follow from the IDL (module_Name for types and enums, members as declared, bounded
strings as char[N + 1]), which the compiler checks against the idlc header.

usage: gen_fields.py IDL OUT_DIR
"""
import re
import sys
from pathlib import Path

PRIMITIVES = {
    "boolean": "bool",
    "octet": "uint8_t",
    "char": "char",
    "short": "int16_t",
    "unsigned short": "uint16_t",
    "long": "int32_t",
    "unsigned long": "uint32_t",
    "long long": "int64_t",
    "unsigned long long": "uint64_t",
    "float": "float",
    "double": "double",
}


class IdlError(Exception):
    pass


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    return re.sub(r"//[^\n]*", " ", text)


def tokenize(text):
    return re.findall(r"@\w+|<|>|\[|\]|\{|\}|;|,|=|[A-Za-z_]\w*|-?\d+|\"[^\"]*\"|\S", text)


class Parser:
    def __init__(self, tokens):
        self.t = tokens
        self.i = 0
        self.module = None
        self.consts = {}
        self.typedefs = {}   # name -> (base cpp type, dims list)
        self.enums = {}      # name -> [enumerators]
        self.structs = []    # (name, [(member, kind, info, is_key)])

    def peek(self, k=0):
        return self.t[self.i + k] if self.i + k < len(self.t) else None

    def take(self, expected=None):
        tok = self.peek()
        if tok is None:
            raise IdlError("unexpected end of file")
        if expected is not None and tok != expected:
            raise IdlError(f"expected '{expected}', got '{tok}' near token {self.i}")
        self.i += 1
        return tok

    def parse(self):
        self.take("module")
        self.module = self.take()
        self.take("{")
        while self.peek() != "}":
            self.definition()
        self.take("}")
        self.take(";")
        if self.peek() is not None:
            raise IdlError("only one module per file is supported")

    def type_spec(self):
        words = [self.take()]
        if words[0] == "unsigned":
            words.append(self.take())
            if self.peek() == "long" and words[-1] == "long":
                words.append(self.take())
        elif words[0] == "long" and self.peek() == "long":
            words.append(self.take())
        name = " ".join(words)
        if name == "string":
            if self.peek() != "<":
                raise IdlError("unbounded strings are not allowed: use string<N>")
            self.take("<")
            bound = self.value()
            self.take(">")
            return ("string", bound)
        if name in PRIMITIVES:
            return ("prim", PRIMITIVES[name])
        if name in self.enums:
            return ("enum", name)
        if name in self.typedefs:
            return ("typedef", name)
        raise IdlError(f"unsupported type '{name}'")

    def value(self):
        tok = self.take()
        if tok.lstrip("-").isdigit():
            return int(tok)
        if tok in self.consts:
            return self.consts[tok]
        raise IdlError(f"expected a number or a constant, got '{tok}'")

    def dims(self):
        out = []
        while self.peek() == "[":
            self.take("[")
            out.append(self.value())
            self.take("]")
        return out

    def definition(self):
        annotations = []
        while self.peek().startswith("@"):
            annotations.append(self.take())
        tok = self.take()
        if tok == "const":
            self.type_spec()
            name = self.take()
            self.take("=")
            self.consts[name] = self.value()
            self.take(";")
        elif tok == "typedef":
            kind, info = self.type_spec()
            name = self.take()
            d = self.dims()
            if kind != "prim" or len(d) != 1:
                raise IdlError(f"typedef {name}: only one-dimensional arrays of primitives")
            self.typedefs[name] = (info, d)
            self.take(";")
        elif tok == "enum":
            name = self.take()
            self.take("{")
            values = []
            while True:
                values.append(self.take())
                if self.take() == "}":
                    break
            self.take(";")
            self.enums[name] = values
        elif tok == "struct":
            if "@final" not in annotations:
                raise IdlError("every struct must be @final (XCDR1 interop, DESIGN.md section 2)")
            name = self.take()
            self.take("{")
            members = []
            while self.peek() != "}":
                is_key = False
                while self.peek().startswith("@"):
                    ann = self.take()
                    if ann == "@key":
                        is_key = True
                    else:
                        raise IdlError(f"{name}: member annotation {ann} is not allowed")
                kind, info = self.type_spec()
                mname = self.take()
                d = self.dims()
                if d:
                    if kind != "prim":
                        raise IdlError(f"{name}.{mname}: arrays of primitives only")
                    kind, info = "array", (info, d)
                elif kind == "typedef":
                    kind, info = "array", self.typedefs[info]
                members.append((mname, kind, info, is_key))
                self.take(";")
            self.take("}")
            self.take(";")
            self.structs.append((name, members))
        else:
            raise IdlError(f"unsupported definition '{tok}'")


def generate(p, idl_text, out_dir):
    ns = p.module
    lines = []
    w = lines.append
    w("// Generated by idl/gen_fields.py from idl/uvms.idl at build time. Do not edit.")
    w("#pragma once")
    w("")
    w("#include <array>")
    w("#include <cstdint>")
    w("#include <string_view>")
    w("#include <tuple>")
    w("#include <type_traits>")
    w("")
    w('#include "uvms.h"')
    w("")
    w(f"namespace {ns}::msg {{")
    w("")
    w("/// The IDL text every type was generated from (stored in recordings).")
    w(f'inline constexpr std::string_view kIdlText = R"uvmsidl({idl_text})uvmsidl";')
    w("")
    w("/// Enum traits: names in declaration order (the enumerator values are 0..N-1).")
    w("template <class E>")
    w("struct EnumTraits;")
    for ename, values in p.enums.items():
        w("template <>")
        w(f"struct EnumTraits<{ns}::{ename}> {{")
        w(f'  static constexpr std::string_view kName = "{ename}";')
        names = ", ".join(f'"{v}"' for v in values)
        w(f"  static constexpr std::array<std::string_view, {len(values)}> kNames = {{{names}}};")
        w("};")
    w("")
    w("template <class E>")
    w("constexpr std::string_view enum_name(E value) {")
    w("  const auto i = static_cast<std::size_t>(value);")
    w('  return i < EnumTraits<E>::kNames.size() ? EnumTraits<E>::kNames[i] : std::string_view("?");')
    w("}")
    w("")
    w("/// Per-type traits: the DDS type name and a visitor over every member in IDL order.")
    w("/// visit(msg, v) calls v(name, member) for each member; `member` is a reference into a")
    w("/// non-const message and a value or const reference into a const one. Arrays arrive as")
    w("/// std::array, bounded strings as eprosima::fastrtps::fixed_string, enums as the enum.")
    w("template <class T>")
    w("struct TypeTraits;")
    for sname, members in p.structs:
        w("template <>")
        w(f"struct TypeTraits<{ns}::{sname}> {{")
        w(f'  static constexpr std::string_view kName = "{ns}::{sname}";')
        w(f'  static constexpr std::string_view kShortName = "{sname}";')
        keys = [m[0] for m in members if m[3]]
        w(f"  static constexpr std::array<std::string_view, {len(keys)}> kKeys = {{"
          + ", ".join(f'"{k}"' for k in keys) + "};")
        w(f"  static constexpr std::size_t kMemberCount = {len(members)};")
        w("  template <class M, class V>")
        w("  static void visit(M& m, V&& v) {")
        for mname, _kind, _info, _key in members:
            w(f'    v(std::string_view("{mname}"), m.{mname}());')
        w("  }")
        w("};")
    w("")
    w("/// Visit every member of a message (const or not).")
    w("template <class M, class V>")
    w("void visit_fields(M& m, V&& v) {")
    w("  TypeTraits<std::remove_const_t<M>>::visit(m, std::forward<V>(v));")
    w("}")
    w("")
    w("/// Every topic type, for dispatch by type name.")
    w("using AllTypes = std::tuple<" + ", ".join(f"{ns}::{s}" for s, _ in p.structs) + ">;")
    w("")
    w("/// X(Name) for every type uvms::Name, for explicit instantiations in backends.")
    w("#define UVMS_MSG_FOR_EACH_TYPE(X) " + " ".join(f"X({s})" for s, _ in p.structs))
    w("")
    w("/// Calls f(std::type_identity<T>{}) for every type T.")
    w("template <class F>")
    w("void for_each_type(F&& f) {")
    for s, _ in p.structs:
        w(f"  f(std::type_identity<{ns}::{s}>{{}});")
    w("}")
    w("")
    w(f"}}  // namespace {ns}::msg")
    (out_dir / "uvms_fields.hpp").write_text("\n".join(lines) + "\n")


def generate_cyclone(p, out_dir):
    ns = p.module
    lines = []
    w = lines.append
    w("// Generated by idl/gen_fields.py from idl/uvms.idl at build time. Do not edit.")
    w("// Converters between the fastddsgen C++ types and the idlc C types (dds/ Cyclone backend).")
    w("#pragma once")
    w("")
    w("#include <algorithm>")
    w("#include <cstddef>")
    w("#include <cstring>")
    w("#include <iterator>")
    w("#include <string_view>")
    w("")
    w('#include "cyclone/uvms.h"')
    w('#include "uvms.h"')
    w("")
    w(f"namespace {ns}::msg::cyclone {{")
    w("")
    for sname, members in p.structs:
        c = f"{ns}_{sname}"
        w(f"inline void to_c(const {ns}::{sname}& in, {c}& out) {{")
        for mname, kind, info, _key in members:
            if kind == "prim":
                w(f"  out.{mname} = in.{mname}();")
            elif kind == "array":
                _base, dims = info
                if len(dims) != 1:
                    raise IdlError(f"{sname}.{mname}: one-dimensional arrays only")
                w(f"  std::copy(in.{mname}().begin(), in.{mname}().end(), std::begin(out.{mname}));")
            elif kind == "enum":
                w(f"  out.{mname} = static_cast<{ns}_{info}>(static_cast<int>(in.{mname}()));")
            elif kind == "string":
                w(f"  static_assert(sizeof out.{mname} == {info} + 1);")
                w(f"  std::memcpy(out.{mname}, in.{mname}().c_str(), in.{mname}().size() + 1);")
            else:
                raise IdlError(f"{sname}.{mname}: unsupported member kind {kind}")
        w("}")
        w(f"inline void from_c(const {c}& in, {ns}::{sname}& out) {{")
        for mname, kind, info, _key in members:
            if kind == "prim":
                w(f"  out.{mname}(in.{mname});")
            elif kind == "array":
                w(f"  std::copy(std::begin(in.{mname}), std::end(in.{mname}), out.{mname}().begin());")
            elif kind == "enum":
                w(f"  out.{mname}(static_cast<{ns}::{info}>(static_cast<int>(in.{mname})));")
            elif kind == "string":
                w(f"  out.{mname}() = in.{mname};  // bounded copy; fixed_string::assign does not terminate")
        w("}")
        w("")
    w("/// One IDL type as the Cyclone backend sees it: its idlc descriptor and converters.")
    w("struct Type {")
    w("  std::string_view name;  ///< the DDS type name, as fastddsgen registers it")
    w("  const dds_topic_descriptor_t* descriptor;")
    w("  std::size_t c_size;  ///< sizeof the idlc C struct")
    w("  void (*to_c)(const void* cpp, void* c);")
    w("  void (*from_c)(const void* c, void* cpp);")
    w("};")
    w("")
    w("inline constexpr Type kTypes[] = {")
    for sname, _members in p.structs:
        c = f"{ns}_{sname}"
        w(f'    {{"{ns}::{sname}", &{c}_desc, sizeof({c}),')
        w(f"     [](const void* a, void* b) {{ to_c(*static_cast<const {ns}::{sname}*>(a), *static_cast<{c}*>(b)); }},")
        w(f"     [](const void* a, void* b) {{ from_c(*static_cast<const {c}*>(a), *static_cast<{ns}::{sname}*>(b)); }}}},")
    w("};")
    w("")
    w("/// The largest idlc C struct: a stack buffer of this size holds any sample.")
    w("inline constexpr std::size_t kMaxCSize = std::max({" +
      ", ".join(f"sizeof({ns}_{s})" for s, _ in p.structs) + "});")
    w("")
    w("/// The type of a DDS type name, or nullptr.")
    w("inline const Type* find_type(std::string_view name) {")
    w("  for (const auto& t : kTypes) {")
    w("    if (t.name == name) return &t;")
    w("  }")
    w("  return nullptr;")
    w("}")
    w("")
    w(f"}}  // namespace {ns}::msg::cyclone")
    (out_dir / "uvms_cyclone.hpp").write_text("\n".join(lines) + "\n")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    idl = Path(sys.argv[1])
    out_dir = Path(sys.argv[2])
    out_dir.mkdir(parents=True, exist_ok=True)
    text = idl.read_text()
    if ")uvmsidl" in text:
        sys.exit(f"{idl}: contains the raw-string delimiter ')uvmsidl'")
    p = Parser(tokenize(strip_comments(text)))
    try:
        p.parse()
    except IdlError as e:
        sys.exit(f"{idl}: {e}")
    generate(p, text, out_dir)
    try:
        generate_cyclone(p, out_dir)
    except IdlError as e:
        sys.exit(f"{idl}: {e}")


if __name__ == "__main__":
    main()
