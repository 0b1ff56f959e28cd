"""Stop conditions over outputs: small, safe expressions such as ``target.omega_norm_deg_s <= 3``.

Grammar: numbers, names ``component.variable``, ``+ - * / **``, comparisons, ``and or not``,
parentheses and the functions ``abs``, ``min``, ``max``, ``sqrt``.  Anything else is rejected
with a clear message (no ``eval`` of arbitrary code).
"""
from __future__ import annotations

import ast
import copy
import math
import operator

_BIN = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
        ast.Div: operator.truediv, ast.Pow: operator.pow}
_CMP = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
        ast.Eq: operator.eq, ast.NotEq: operator.ne}
_FUN = {"abs": abs, "min": min, "max": max, "sqrt": math.sqrt}


class ConditionError(ValueError):
    pass


def _dotted(node) -> str | None:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
        return ".".join(reversed(parts))
    return None


class Condition:
    """A compiled expression; :attr:`names` lists the ``component.variable`` names it reads.

    The expression is checked node by node against the grammar, its names are rewritten to
    ``env["component.variable"]`` and the checked tree is compiled to Python bytecode (evaluated
    without builtins), so no step walks the tree.  An
    arithmetic error while evaluating (``x / 0``, ``sqrt(-1)``, an overflowing ``**``) raises
    :class:`ConditionError` naming the expression.
    """

    def __init__(self, text: str):
        self.text = text
        if not isinstance(text, str) or not text.strip():
            raise ConditionError(f"stop condition {text!r}: empty expression")
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as exc:
            where = f" at column {exc.offset}" if exc.offset else ""
            raise ConditionError(f"stop condition '{text}': syntax error: {exc.msg}{where}") from None
        except (ValueError, RecursionError, MemoryError) as exc:   # e.g. null bytes, deep nesting
            raise ConditionError(f"stop condition '{text}': not an expression ({type(exc).__name__})") from None
        self.names: list[str] = []
        try:
            body = self._check(tree.body)
        except RecursionError:
            raise ConditionError(f"stop condition '{text}': nested too deeply") from None
        self._body = body
        expr = ast.fix_missing_locations(ast.Expression(copy.deepcopy(body)))
        self._code = compile(expr, "<stop condition>", "eval")
        self._globals = {"__builtins__": {}, **{f"_f_{k}": f for k, f in _FUN.items()}}

    def _check(self, n):
        """The node rewritten for evaluation, or ConditionError for anything outside the grammar."""
        if isinstance(n, ast.Constant) and isinstance(n.value, (int, float)) and not isinstance(n.value, bool):
            return ast.Constant(float(n.value))
        name = _dotted(n)
        if name is not None and "." in name:
            if name not in self.names:
                self.names.append(name)
            return ast.Subscript(ast.Name("env", ast.Load()), ast.Constant(name), ast.Load())
        if isinstance(n, ast.BinOp) and type(n.op) in _BIN:
            return ast.BinOp(self._check(n.left), n.op, self._check(n.right))
        if isinstance(n, ast.UnaryOp) and isinstance(n.op, (ast.USub, ast.UAdd, ast.Not)):
            return ast.UnaryOp(n.op, self._check(n.operand))
        if isinstance(n, ast.Compare) and all(type(o) in _CMP for o in n.ops):
            return ast.Compare(self._check(n.left), n.ops, [self._check(c) for c in n.comparators])
        if isinstance(n, ast.BoolOp):
            return ast.BoolOp(n.op, [self._check(v) for v in n.values])
        if (isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id in _FUN
                and not n.keywords and n.args and not any(isinstance(a, ast.Starred) for a in n.args)):
            return ast.Call(ast.Name(f"_f_{n.func.id}", ast.Load()), [self._check(a) for a in n.args], [])
        raise ConditionError(f"stop condition '{self.text}': '{ast.unparse(n)}' is not allowed "
                             "(use component.variable names, numbers, arithmetic, comparisons, "
                             "and/or/not, abs/min/max/sqrt)")

    def __call__(self, env) -> bool:
        try:
            return bool(eval(self._code, self._globals, {"env": env}))
        except (ArithmeticError, ValueError, TypeError) as exc:
            raise ConditionError(f"stop condition '{self.text}': {type(exc).__name__}: {exc}") from None


class _Reads(ast.NodeTransformer):
    """``env["c.v"]`` -> ``_b<k>[<index>]``: read the value straight from the master's buffer."""

    def __init__(self, sources, bound):
        self.sources, self.bound = sources, bound

    def visit_Subscript(self, node):
        if isinstance(node.value, ast.Name) and node.value.id == "env" and isinstance(node.slice, ast.Constant):
            buf, index = self.sources[node.slice.value]
            key = next((k for k, b in self.bound.items() if b is buf), None)
            if key is None:
                key = f"_b{len(self.bound)}"
                self.bound[key] = buf
            return ast.Subscript(ast.Name(key, ast.Load()), ast.Constant(index), ast.Load())
        return self.generic_visit(node)


class FirstTrue:
    """The index of the first of ``conditions`` that holds now (-1: none), in one evaluation.

    ``sources`` maps every ``component.variable`` the conditions read to ``(buffer, index)``
    (:meth:`orchestrator.master.Master.value_source`): the compiled chain
    ``0 if c0 else 1 if c1 else ... -1`` reads the buffers directly, without building a dict of
    values at every step.  An evaluation error is reported by the condition that fails
    (:class:`ConditionError`), as :meth:`Condition.__call__` does.
    """

    def __init__(self, conditions: list[Condition], sources: dict):
        self.conditions = list(conditions)
        self._sources = sources
        bound: dict = {}
        chain: ast.expr = ast.Constant(-1)
        for i in reversed(range(len(self.conditions))):
            test = _Reads(sources, bound).visit(copy.deepcopy(self.conditions[i]._body))
            chain = ast.IfExp(test, ast.Constant(i), chain)
        self._code = compile(ast.fix_missing_locations(ast.Expression(chain)), "<stop conditions>", "eval")
        self._globals = {"__builtins__": {}, **{f"_f_{k}": f for k, f in _FUN.items()}, **bound}

    def __call__(self) -> int:
        try:
            return eval(self._code, self._globals)
        except (ArithmeticError, ValueError, TypeError):
            env = {n: buf[i] for n, (buf, i) in self._sources.items()}
            for c in self.conditions:       # the one that fails raises ConditionError with its text
                c(env)
            raise
