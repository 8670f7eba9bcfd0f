"""gdb-side half of the oracle: run inside ``gdb -batch -nx -x gdb_oracle.py`` (gdb's Python).

Reads a JSON list of C expressions from the file named by $ORACLE_IN and writes, for each one,
what gdb itself says: its address, size and type, and for a bitfield the bit position and size
(taken from the containing struct's ``Type.fields()``, looking through anonymous members).
Errors are recorded per expression, never fatal, so one bad entry cannot hide the others.
"""

import json
import os

import gdb


def field_bits(struct_type, name):
    for field in struct_type.strip_typedefs().fields():
        if field.name == name:
            return field.bitpos, field.bitsize, field.type
        if (not field.name or field.is_base_class) and field.type.strip_typedefs().code in (
            gdb.TYPE_CODE_STRUCT,
            gdb.TYPE_CODE_UNION,
        ):
            found = field_bits(field.type, name)
            if found:
                return found[0] + field.bitpos, found[1], found[2]
    return None


_msyms = None


def minimal_symbol_addresses(name):
    """Addresses of gdb's minimal symbols ``name.N``: a static of a function that was only ever
    inlined has no block gdb can scope it by, but its suffixed ELF symbol still exists."""
    global _msyms
    if _msyms is None:
        _msyms = {}
        for line in gdb.execute("maint print msymbols", to_string=True).splitlines():
            parts = line.split()
            for i, part in enumerate(parts[:-1]):
                if part.startswith("0x"):
                    _msyms.setdefault(parts[i + 1], []).append(int(part, 16))
                    break
    return sorted(a for sym, addrs in _msyms.items() for a in addrs
                  if sym.startswith(name + ".") and sym[len(name) + 1:].isdigit())


def plain_value(value):
    """The value as JSON: numbers as numbers, enums by name, pointers as their address."""
    code = value.type.strip_typedefs().code
    if code in (gdb.TYPE_CODE_INT, gdb.TYPE_CODE_CHAR):
        return int(value)
    if code == gdb.TYPE_CODE_BOOL:
        return bool(value)
    if code == gdb.TYPE_CODE_FLT:
        return float(value)
    if code in (gdb.TYPE_CODE_PTR, gdb.TYPE_CODE_REF, gdb.TYPE_CODE_RVALUE_REF):
        return int(value.cast(gdb.lookup_type("unsigned long long"))) if code == gdb.TYPE_CODE_PTR \
            else None
    if code == gdb.TYPE_CODE_ENUM:
        return str(value)
    return None


def storage_address(expr):
    """Where a reference variable itself lives (gdb's value.address is its referent's)."""
    text = gdb.execute(f"info address {expr}", to_string=True)
    return int(text.split(" at address ")[1].split()[0].rstrip("."), 16)


results = []
with open(os.environ["ORACLE_IN"]) as handle:
    query = json.load(handle)
for item in query:
    expr, parent, member = item["expr"], item.get("parent"), item.get("member")
    try:
        if parent is not None:
            pvalue = gdb.parse_and_eval(parent)
            bitpos, bitsize, ftype = field_bits(pvalue.type, member)
            base = int(pvalue.address)
            answer = {"address": base + bitpos // 8, "bit_offset": bitpos % 8,
                      "bit_size": bitsize, "size": ftype.sizeof, "type": str(ftype)}
            if item.get("value"):
                answer["value"] = plain_value(pvalue[member])
            results.append(answer)
        else:
            value = gdb.parse_and_eval(expr)
            is_ref = value.type.code in (gdb.TYPE_CODE_REF, gdb.TYPE_CODE_RVALUE_REF)
            address = storage_address(expr) if is_ref else int(value.address)
            answer = {"address": address, "size": value.type.sizeof,
                      "type": str(value.type), "bit_offset": None, "bit_size": None}
            if item.get("value"):
                answer["value"] = plain_value(value)
            results.append(answer)
    except Exception as exc:  # recorded, compared by the test
        if "::" in expr and parent is None:
            candidates = minimal_symbol_addresses(expr.rpartition("::")[2])
            if candidates:
                results.append({"candidates": candidates})
                continue
        results.append({"error": str(exc)})
with open(os.environ["ORACLE_OUT"], "w") as handle:
    json.dump(results, handle)
