"""CI gates over ``report.json``: ``--fail-if 'true_distance_error_m.max>1.5'``.

An expression is ``KEY OP VALUE``: KEY a dotted path into the report document (list items by
index: ``per_loop.0.completed``), OP one of ``> >= < <= == !=``, VALUE a number or
``true``/``false``. The gate *fails* when the expression holds. A malformed expression, an
unknown key, a key that is not a number or boolean, or one with no value (no samples) is a
:class:`~auvcover.errors.ReportError` (exit 2): a gate that cannot be evaluated must not pass.
"""

from __future__ import annotations

import math
import operator
import re
from dataclasses import dataclass
from typing import Any

from ..errors import ReportError

__all__ = ["Gate", "GateResult", "parse_gate", "lookup", "evaluate_gates"]

_OPS = {
    ">=": operator.ge,
    "<=": operator.le,
    "==": operator.eq,
    "!=": operator.ne,
    ">": operator.gt,
    "<": operator.lt,
}
_EXPR = re.compile(r"^\s*([A-Za-z0-9_.\-]+)\s*(>=|<=|==|!=|>|<)\s*(\S+)\s*$")


@dataclass(frozen=True)
class Gate:
    """A parsed ``--fail-if`` expression."""

    expr: str
    key: str
    op: str
    threshold: float | bool


@dataclass(frozen=True)
class GateResult:
    """``failed`` is True when the expression holds for ``value``."""

    gate: Gate
    value: float | bool
    failed: bool

    def describe(self) -> str:
        return f"{self.gate.expr} (value {self.value!r})"


def parse_gate(expr: str) -> Gate:
    """Parse ``KEY OP VALUE``; raise :class:`ReportError` naming the flag when malformed."""
    m = _EXPR.match(expr)
    where = f"--fail-if {expr!r}"
    if not m:
        raise ReportError(
            "expected KEY OP VALUE with OP one of > >= < <= == !=",
            where=where,
            hint="e.g. 'true_distance_error_m.max>1.5'",
        )
    key, op, raw = m.groups()
    low = raw.lower()
    threshold: float | bool
    if low in ("true", "false"):
        threshold = low == "true"
    else:
        try:
            threshold = float(raw)
        except ValueError:
            raise ReportError(
                f"threshold {raw!r} is not a number or true/false", where=where
            ) from None
        if not math.isfinite(threshold):
            raise ReportError(f"threshold {raw!r} is not finite", where=where)
    return Gate(expr=expr, key=key, op=op, threshold=threshold)


def _keys_hint(node: Any) -> str:
    if isinstance(node, dict):
        keys = sorted(str(k) for k in node)
        shown = ", ".join(keys[:12]) + (", …" if len(keys) > 12 else "")
        return f"keys here: {shown}"
    if isinstance(node, list):
        return f"a list of {len(node)} items: use an index 0…{len(node) - 1}"
    return "this is a value, not a mapping"


def lookup(doc: Any, key: str, where: str) -> Any:
    """Value at dotted ``key`` in ``doc``; :class:`ReportError` naming the bad part."""
    node = doc
    done: list[str] = []
    for part in key.split("."):
        nxt: Any = None
        found = False
        if isinstance(node, dict) and part in node:
            nxt, found = node[part], True
        elif isinstance(node, list) and part.lstrip("-").isdigit():
            i = int(part)
            if -len(node) <= i < len(node):
                nxt, found = node[i], True
        if not found:
            at = ".".join(done) or "the top level"
            raise ReportError(
                f"unknown key {key!r}: no {part!r} in {at}", where=where, hint=_keys_hint(node)
            )
        node = nxt
        done.append(part)
    return node


def evaluate_gates(doc: dict[str, Any], exprs: list[str] | tuple[str, ...]) -> list[GateResult]:
    """Evaluate every expression against the report document.

    Returns one :class:`GateResult` per expression, in order; raises :class:`ReportError`
    for an expression that cannot be evaluated.
    """
    gates = [parse_gate(e) for e in exprs]
    out = []
    for g in gates:
        where = f"--fail-if {g.expr!r}"
        value = lookup(doc, g.key, where)
        if value is None:
            raise ReportError(f"{g.key} has no value in this report (no samples)", where=where)
        if isinstance(g.threshold, bool):
            if not isinstance(value, bool):
                raise ReportError(f"{g.key} is {value!r}, not true/false", where=where)
            if g.op not in ("==", "!="):
                raise ReportError("compare true/false with == or !=", where=where)
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ReportError(
                f"{g.key} is not a number ({type(value).__name__})",
                where=where,
                hint=_keys_hint(value),
            )
        out.append(GateResult(gate=g, value=value, failed=bool(_OPS[g.op](value, g.threshold))))
    return out
