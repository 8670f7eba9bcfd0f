"""Runs inside ``gdb-multiarch -batch -nx -x gdb_probe.py ELF``: gdb's own view of expressions.

Reads a JSON list of C expressions from $PROBE_IN and writes to $PROBE_OUT, for each, its
address and size as gdb computes them (or the error gdb gave), so the test can compare the
workbench's variable tree of the ARM ELF with an independent reader of the same DWARF.
"""

import json
import os

import gdb

results = {}
with open(os.environ["PROBE_IN"]) as handle:
    expressions = json.load(handle)
for expr in expressions:
    try:
        value = gdb.parse_and_eval(expr)
        results[expr] = {"address": int(value.address), "size": value.type.sizeof,
                         "type": str(value.type)}
    except gdb.error as exc:
        results[expr] = {"error": str(exc)}
with open(os.environ["PROBE_OUT"], "w") as handle:
    json.dump(results, handle)
