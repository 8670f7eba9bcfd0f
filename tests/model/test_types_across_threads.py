"""Types resolved on two threads at once: the window's GUI thread (the tree) and the link
thread (the plots' channels) share one ``Program``. A half-built type seen by the other
thread made a restored session's plots fail ("balance_state is a balance_state_t, not a
struct or union") in about one restore of five."""

from __future__ import annotations

import threading

from firmware_bridge.native import SIM_LIBRARY
from workbench.introspect.program import IntrospectError, Program

THREADS = 4
ROUNDS = 3


def test_every_variable_resolves_the_same_on_several_threads_at_once(native_file) -> None:
    for _ in range(ROUNDS):
        program = Program.load(str(native_file(SIM_LIBRARY)), use_cache=False)
        names = [v.name for v in program.variables]
        errors: list[str] = []

        def walk(order: list[str], prog: Program = program, out: list[str] = errors) -> None:
            for name in order:
                try:
                    node = prog.resolve(name)
                    if node.type.strip().kind in ("struct", "union"):
                        prog.children(node)
                except IntrospectError as exc:
                    out.append(str(exc))

        threads = [threading.Thread(target=walk, args=(names if i % 2 else names[::-1],))
                   for i in range(THREADS)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert errors == []
