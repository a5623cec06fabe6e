"""The tracing backend: every operation is recorded (comparisons included, never a silent
Python bool), branches on traced values are refused, and the emitted Python computes what
the generic code computes on floats, running only the branch a ``cond`` takes."""

from __future__ import annotations

import math

import pytest

from wig_gym.physics.backend import FLOAT
from wig_gym.physics.trace import Op, Struct, Sym, Tracer, emit_c, emit_py


def program(B, X):
    a, b = X.a, X.b
    same = (a == b) | (a != 0.0)
    calls = []

    def costly():
        calls.append(1)
        return B.sin(a) * b

    c = B.cond(a <= 0.0, lambda: 0.0, costly)
    return B.where(same, c + 1.0, B.minimum(a, b)), calls


def test_comparisons_are_recorded_not_python_bools():
    tr = Tracer()
    X = Struct(tr, "X", ("a", "b"))
    for op, val in (("==", X.a == 0.0), ("!=", X.a != X.b), ("<", X.a < 1.0),
                    (">=", 1.0 >= X.a)):
        assert isinstance(val, Sym), op
    assert [o.op for o in tr.ops if o.op in ("==", "!=", "<", ">=", "<=")] == [
        "==", "!=", "<", "<="]  # (1.0 >= a is recorded as a <= 1.0)
    with pytest.raises(TypeError, match="branch"):
        bool(X.a == 0.0)


@pytest.mark.parametrize(("a", "b"), [(0.5, 2.0), (-1.0, 3.0), (0.0, 0.0), (2.0, 2.0)])
def test_the_emitted_python_gives_the_float_results_and_runs_one_branch(a, b):
    tr = Tracer()
    X = Struct(tr, "X", ("a", "b"))
    out, _ = program(tr.backend(), X)
    src = "\n".join(emit_py([*tr.ops, Op("out", None, (0, out))], {"X": "X"}, 999))
    ns = {"_sin": math.sin, "_cos": math.cos, "_sqrt": math.sqrt}
    exec("def f(X):\n" + "\n".join("    " + ln for ln in src.splitlines())
         + "\n    return r0\n", ns)
    want, calls = program(FLOAT, type("X", (), {"a": a, "b": b}))
    assert ns["f"]([a, b]) == want
    assert len(calls) == (0 if a <= 0.0 else 1)
    # In C the taken branch is an if/else too.
    c = "\n".join(emit_c([*tr.ops, Op("out", None, (0, out))], {"X": "X"}, "return 1;"))
    assert "if (" in c and "} else {" in c


def test_a_branch_may_not_store():
    tr = Tracer()
    X = Struct(tr, "X", ("a",))

    def storing():
        X.a = 1.0
        return 0.0

    with pytest.raises(ValueError, match="may not store"):
        tr.cond(X.a > 0.0, storing, lambda: 0.0)
