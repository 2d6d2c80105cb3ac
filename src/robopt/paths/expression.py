"""A safe parser for curve expressions such as ``"2.65 + 0.85*cos(2*pi*u)"``.

The text is parsed with :mod:`ast` and checked against a whitelist; the tree
is then turned into nested Python closures that evaluate it on numpy arrays.
Nothing is ever passed to ``eval``, ``exec`` or ``compile``.

Allowed: numbers, the variable (``u`` by default), the constants ``pi`` and
``e``, ``+ - * / **``, unary ``+``/``-``, and calls to

    sin cos tan asin acos atan atan2 sinh cosh tanh exp log log10 sqrt abs
    min max hypot

``min`` and ``max`` are element-wise over two or more arguments.  Refused:
attribute access, subscripts, lambdas, comprehensions, strings, any other
name or call, constant exponents of magnitude above :data:`MAX_EXPONENT`,
text longer than :data:`MAX_LENGTH` characters and trees deeper than
:data:`MAX_DEPTH`.

Derivatives are exact: the closures carry second-order forward-mode
automatic differentiation (value, first and second derivative with respect
to the variable), so no finite-difference step is involved.
"""

from __future__ import annotations

import ast
import math

import numpy as np

from robopt.errors import InputError

#: Longest expression text accepted (characters).
MAX_LENGTH = 500
#: Deepest nesting of syntax-tree nodes accepted.
MAX_DEPTH = 50
#: Largest magnitude of a constant exponent.
MAX_EXPONENT = 100.0

CONSTANTS = {"pi": math.pi, "e": math.e}

_ALLOWED = (
    "numbers, the variable {var}, the constants pi and e, + - * / **, unary minus, "
    "and calls to sin cos tan asin acos atan atan2 sinh cosh tanh exp log log10 "
    "sqrt abs min max hypot"
)

_NODE_NAMES = {
    ast.Attribute: "attribute access",
    ast.Subscript: "subscripts",
    ast.Lambda: "lambdas",
    ast.ListComp: "comprehensions",
    ast.SetComp: "comprehensions",
    ast.DictComp: "comprehensions",
    ast.GeneratorExp: "comprehensions",
    ast.List: "lists",
    ast.Tuple: "tuples",
    ast.Dict: "dicts",
    ast.Set: "sets",
    ast.Compare: "comparisons",
    ast.BoolOp: "boolean operators",
    ast.IfExp: "conditional expressions",
    ast.NamedExpr: "assignments",
    ast.Starred: "starred arguments",
    ast.JoinedStr: "strings",
}


class Jet:
    """A value with its first and second derivatives, arrays of shape (N,).

    ``d`` and ``dd`` are ``None`` when not requested (evaluation order 0 or 1).
    """

    __slots__ = ("v", "d", "dd")

    def __init__(self, v, d=None, dd=None):
        self.v, self.d, self.dd = v, d, dd

    @classmethod
    def constant(cls, c, like, order):
        """A constant ``c`` broadcast to ``like``'s shape."""
        v = np.full_like(like, c, dtype=float)
        z = np.zeros_like(v)
        return cls(v, z if order >= 1 else None, z if order >= 2 else None)


# -- jet arithmetic -----------------------------------------------------------------
def _add(a, b):
    return Jet(a.v + b.v, None if a.d is None else a.d + b.d, None if a.dd is None else a.dd + b.dd)


def _sub(a, b):
    return Jet(a.v - b.v, None if a.d is None else a.d - b.d, None if a.dd is None else a.dd - b.dd)


def _neg(a):
    return Jet(-a.v, None if a.d is None else -a.d, None if a.dd is None else -a.dd)


def _mul(a, b):
    v = a.v * b.v
    if a.d is None:
        return Jet(v)
    d = a.d * b.v + a.v * b.d
    if a.dd is None:
        return Jet(v, d)
    return Jet(v, d, a.dd * b.v + 2.0 * a.d * b.d + a.v * b.dd)


def _div(a, b):
    q = a.v / b.v
    if a.d is None:
        return Jet(q)
    dq = (a.d - q * b.d) / b.v
    if a.dd is None:
        return Jet(q, dq)
    return Jet(q, dq, (a.dd - 2.0 * dq * b.d - q * b.dd) / b.v)


def _chain(a, f, f1, f2):
    """``f(a)`` given ``f`` and its first two derivatives ``f1``, ``f2``."""
    v = f(a.v)
    if a.d is None:
        return Jet(v)
    g1 = f1(a.v, v)
    d = g1 * a.d
    if a.dd is None:
        return Jet(v, d)
    return Jet(v, d, f2(a.v, v) * a.d**2 + g1 * a.dd)


def _power_const(a, c):
    """``a ** c`` for a constant exponent ``c``."""
    if c == 0.0:
        return Jet.constant(1.0, a.v, 0 if a.d is None else (1 if a.dd is None else 2))
    if c == 1.0:
        return a
    return _chain(
        a,
        lambda x: np.power(x, c),
        lambda x, v: c * np.power(x, c - 1.0),
        lambda x, v: c * (c - 1.0) * np.power(x, c - 2.0),
    )


def _power(a, b):
    """``a ** b`` for a variable exponent: ``exp(b log a)``."""
    return _UNARY["exp"](_mul(b, _UNARY["log"](a)))


def _atan2(y, x):
    v = np.arctan2(y.v, x.v)
    if y.d is None:
        return Jet(v)
    r2 = x.v**2 + y.v**2
    n = x.v * y.d - y.v * x.d
    d = n / r2
    if y.dd is None:
        return Jet(v, d)
    n1 = x.v * y.dd - y.v * x.dd
    r21 = 2.0 * (x.v * x.d + y.v * y.d)
    return Jet(v, d, n1 / r2 - n * r21 / r2**2)


def _hypot(x, y):
    h = np.hypot(x.v, y.v)
    if x.d is None:
        return Jet(h)
    d = (x.v * x.d + y.v * y.d) / h
    if x.dd is None:
        return Jet(h, d)
    return Jet(h, d, (x.d**2 + y.d**2 + x.v * x.dd + y.v * y.dd - d**2) / h)


def _pick(mask, a, b):
    w = np.where
    return Jet(
        w(mask, a.v, b.v),
        None if a.d is None else w(mask, a.d, b.d),
        None if a.dd is None else w(mask, a.dd, b.dd),
    )


def _min(*args):
    out = args[0]
    for b in args[1:]:
        out = _pick(out.v <= b.v, out, b)
    return out


def _max(*args):
    out = args[0]
    for b in args[1:]:
        out = _pick(out.v >= b.v, out, b)
    return out


def _unary(f, f1, f2):
    return lambda a: _chain(a, f, f1, f2)


_LN10 = math.log(10.0)

# name -> jet function of one argument; derivatives f'(x), f''(x) given (x, f(x)).
_UNARY = {
    "sin": _unary(np.sin, lambda x, v: np.cos(x), lambda x, v: -v),
    "cos": _unary(np.cos, lambda x, v: -np.sin(x), lambda x, v: -v),
    "tan": _unary(np.tan, lambda x, v: 1.0 + v**2, lambda x, v: 2.0 * v * (1.0 + v**2)),
    "asin": _unary(np.arcsin, lambda x, v: 1.0 / np.sqrt(1.0 - x**2),
                   lambda x, v: x / (1.0 - x**2) ** 1.5),
    "acos": _unary(np.arccos, lambda x, v: -1.0 / np.sqrt(1.0 - x**2),
                   lambda x, v: -x / (1.0 - x**2) ** 1.5),
    "atan": _unary(np.arctan, lambda x, v: 1.0 / (1.0 + x**2),
                   lambda x, v: -2.0 * x / (1.0 + x**2) ** 2),
    "sinh": _unary(np.sinh, lambda x, v: np.cosh(x), lambda x, v: v),
    "cosh": _unary(np.cosh, lambda x, v: np.sinh(x), lambda x, v: v),
    "tanh": _unary(np.tanh, lambda x, v: 1.0 - v**2, lambda x, v: -2.0 * v * (1.0 - v**2)),
    "exp": _unary(np.exp, lambda x, v: v, lambda x, v: v),
    "log": _unary(np.log, lambda x, v: 1.0 / x, lambda x, v: -1.0 / x**2),
    "log10": _unary(np.log10, lambda x, v: 1.0 / (x * _LN10), lambda x, v: -1.0 / (x**2 * _LN10)),
    "sqrt": _unary(np.sqrt, lambda x, v: 0.5 / v, lambda x, v: -0.25 / (v * x)),
    "abs": _unary(np.abs, lambda x, v: np.sign(x), lambda x, v: np.zeros_like(x)),
}

# name -> (jet function, allowed argument counts as (min, max or None))
_FUNCTIONS = {name: (fn, (1, 1)) for name, fn in _UNARY.items()}
_FUNCTIONS.update(
    atan2=(_atan2, (2, 2)),
    hypot=(_hypot, (2, 2)),
    min=(_min, (2, None)),
    max=(_max, (2, None)),
)

_BINARY = {ast.Add: _add, ast.Sub: _sub, ast.Mult: _mul, ast.Div: _div}


# -- the translator -----------------------------------------------------------------
class _Translator:
    """Checks an :mod:`ast` tree and turns it into a closure ``f(var_jet) -> Jet``."""

    def __init__(self, text, field, source, var):
        self.text, self.field, self.source, self.var = text, field, source, var

    def refuse(self, what):
        allowed = _ALLOWED.format(var=self.var)
        raise InputError(self.field, self.text, f"{what} not allowed; allowed: {allowed}", self.source)

    def build(self, node, depth=1):
        """Return ``(closure, constant)``; ``constant`` is a float or None."""
        if depth > MAX_DEPTH:
            self.refuse(f"nesting deeper than {MAX_DEPTH} levels")
        method = getattr(self, "_" + type(node).__name__, None)
        if method is None:
            self.refuse(_NODE_NAMES.get(type(node), f"{type(node).__name__} nodes"))
        return method(node, depth)

    def _Expression(self, node, depth):
        return self.build(node.body, depth + 1)

    def _Constant(self, node, depth):
        value = node.value
        if isinstance(value, str):
            self.refuse("strings")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.refuse(f"the constant {value!r}")
        try:
            c = float(value)
        except OverflowError:
            self.refuse("a number this large")
        if not math.isfinite(c):
            self.refuse("a non-finite number")
        return self._const(c)

    def _const(self, c):
        return (lambda t: Jet.constant(c, t.v, _order(t))), c

    def _Name(self, node, depth):
        if node.id == self.var:
            return (lambda t: t), None
        if node.id in CONSTANTS:
            return self._const(CONSTANTS[node.id])
        self.refuse(f"the name {node.id!r}")

    def _UnaryOp(self, node, depth):
        f, c = self.build(node.operand, depth + 1)
        if isinstance(node.op, ast.USub):
            return (lambda t: _neg(f(t))), (None if c is None else -c)
        if isinstance(node.op, ast.UAdd):
            return f, c
        self.refuse(f"the operator {type(node.op).__name__}")

    def _BinOp(self, node, depth):
        fa, ca = self.build(node.left, depth + 1)
        fb, cb = self.build(node.right, depth + 1)
        if isinstance(node.op, ast.Pow):
            return self._pow(fa, ca, fb, cb)
        op = _BINARY.get(type(node.op))
        if op is None:
            self.refuse(f"the operator {type(node.op).__name__}")
        return self._fold(lambda t: op(fa(t), fb(t)), ca, cb)

    def _pow(self, fa, ca, fb, cb):
        if cb is None:
            return (lambda t: _power(fa(t), fb(t))), None
        if not abs(cb) <= MAX_EXPONENT:
            self.refuse(f"the exponent {cb!r} (magnitude above {MAX_EXPONENT:g})")
        return self._fold(lambda t: _power_const(fa(t), cb), ca, cb)

    def _fold(self, f, *consts):
        """Mark ``f`` constant (with its value) when all its operands are."""
        if any(c is None for c in consts):
            return f, None
        with np.errstate(all="ignore"):
            value = float(f(Jet(np.zeros(1))).v[0])
        return f, value

    def _Call(self, node, depth):
        if not isinstance(node.func, ast.Name):
            what = _NODE_NAMES.get(type(node.func), type(node.func).__name__)
            self.refuse(f"calling the result of {what}")
        name = node.func.id
        if name not in _FUNCTIONS:
            self.refuse(f"calling {name!r}")
        if node.keywords:
            self.refuse("keyword arguments")
        fn, (lo, hi) = _FUNCTIONS[name]
        n = len(node.args)
        if n < lo or (hi is not None and n > hi):
            want = f"{lo}" if lo == hi else f"at least {lo}"
            self.refuse(f"{name}() with {n} arguments (it takes {want})")
        built = [self.build(a, depth + 1) for a in node.args]
        funcs = [b[0] for b in built]
        return self._fold(lambda t: fn(*(g(t) for g in funcs)), *(b[1] for b in built))


def _order(t):
    return 0 if t.d is None else (1 if t.dd is None else 2)


class CompiledExpression:
    """A checked expression of one variable, evaluated on numpy arrays.

    Use :func:`compile_expression` to make one.

    Attributes
    ----------
    text : str
        The source text.
    variable : str
        The variable's name.
    constant : float or None
        The value if the expression does not depend on the variable.
    """

    def __init__(self, text, variable, closure, constant):
        self.text, self.variable = text, variable
        self._f, self.constant = closure, constant

    def __call__(self, t):
        """Values at ``t``, shape (N,) for ``t`` of shape (N,)."""
        return self.jet(t, order=0)[0]

    def jet(self, t, order=2):
        """Value and derivatives with respect to the variable.

        Parameters
        ----------
        t : array_like, shape (N,)
            Values of the variable.
        order : {0, 1, 2}
            Highest derivative wanted.

        Returns
        -------
        tuple of ``order + 1`` ndarrays, each shape (N,)
            ``f(t)``, ``f'(t)``, ``f''(t)``; exact (forward-mode automatic
            differentiation), not finite differences.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        seed = Jet(t, np.ones_like(t) if order >= 1 else None, np.zeros_like(t) if order >= 2 else None)
        with np.errstate(all="ignore"):
            out = self._f(seed)
        parts = (out.v, out.d, out.dd)[: order + 1]
        return tuple(np.broadcast_to(p, t.shape).astype(float) for p in parts)

    def __repr__(self):
        return f"CompiledExpression({self.text!r})"


def compile_expression(text, *, field="expression", source=None, variable="u",
                       check_range=None, check_samples=1001):
    """Parse and check ``text``; return a vectorised :class:`CompiledExpression`.

    Parameters
    ----------
    text : str
        The expression, at most :data:`MAX_LENGTH` characters.
    field, source : str
        Named in error messages (the file field and the file).
    variable : str
        Name of the independent variable.
    check_range : (float, float) or None
        If given, the expression is evaluated at ``check_samples`` equal steps
        over this closed range and must be finite everywhere.

    Raises
    ------
    InputError
        For anything outside the whitelist (see the module docstring) or
        non-finite values over ``check_range``.
    """
    if not isinstance(text, str):
        raise InputError(field, text, "an expression string", source)
    if len(text) > MAX_LENGTH:
        raise InputError(field, text, f"an expression of at most {MAX_LENGTH} characters", source)
    if not text.strip():
        raise InputError(field, text, "a non-empty expression", source)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as exc:
        msg = getattr(exc, "msg", None) or type(exc).__name__
        raise InputError(field, text, f"a valid expression ({msg})", source) from None
    closure, constant = _Translator(text, field, source, variable).build(tree)
    expr = CompiledExpression(text, variable, closure, constant)
    if check_range is not None:
        _check_finite(expr, check_range, check_samples, field, source)
    return expr


def _check_finite(expr, check_range, samples, field, source):
    t = np.linspace(float(check_range[0]), float(check_range[1]), int(samples))
    v = expr(t)
    bad = ~np.isfinite(v)
    if np.any(bad):
        at = float(t[np.argmax(bad)])
        raise InputError(
            field, expr.text,
            f"finite values over {expr.variable} in [{t[0]:g}, {t[-1]:g}] "
            f"(it is {v[np.argmax(bad)]} at {expr.variable}={at:g})", source)
