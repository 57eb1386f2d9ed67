"""Launch substitutions in YAML launch files: ``$(var n)``, ``$(env N [default])``, ...

Grammar of the real launch frontend: ``$(name arg arg ...)``, arguments separated by spaces,
single-quoted arguments may hold spaces, substitutions nest (``$(eval '$(var a) * 2')``).
"""

from __future__ import annotations

import math
import os
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from . import ament
from .errors import CliError

SUPPORTED = (
    "var",
    "env",
    "optenv",
    "find-pkg-share",
    "find-pkg-prefix",
    "dirname",
    "filename",
    "eval",
    "anon",
)


@dataclass
class Subst:
    name: str
    args: list[list[str | Subst]]


@dataclass
class Context:
    """What substitutions see: launch configurations (args and lets) and the current file."""

    variables: dict[str, str] = field(default_factory=dict)
    path: Path | None = None
    descriptions: dict[str, str] = field(default_factory=dict)
    anon: dict[str, str] = field(default_factory=dict)

    def child(self, path: Path | None = None) -> Context:
        return Context(dict(self.variables), path or self.path, dict(self.descriptions), self.anon)


def parse(text: str) -> list[str | Subst]:
    parts, pos = _parse_text(text, 0, inside=False)
    return parts


def _parse_text(text: str, pos: int, inside: bool) -> tuple[list[str | Subst], int]:
    """Plain text and substitutions until the end (or, inside a quoted argument, the quote)."""
    parts: list[str | Subst] = []
    buf = ""
    while pos < len(text):
        if text.startswith("$(", pos):
            if buf:
                parts.append(buf)
                buf = ""
            sub, pos = _parse_subst(text, pos)
            parts.append(sub)
        elif inside and text[pos] == "'":
            break
        else:
            buf += text[pos]
            pos += 1
    if buf:
        parts.append(buf)
    return parts, pos


def _parse_subst(text: str, start: int) -> tuple[Subst, int]:
    pos = start + 2
    name = ""
    while pos < len(text) and text[pos] not in " )":
        name += text[pos]
        pos += 1
    if not name:
        raise CliError(f"Empty substitution at column {start + 1} of '{text}'")
    args: list[list[str | Subst]] = []
    while True:
        while pos < len(text) and text[pos] == " ":
            pos += 1
        if pos >= len(text):
            raise CliError(f"Unterminated substitution '$({name} ...' in '{text}' (missing ')')")
        if text[pos] == ")":
            return Subst(name, args), pos + 1
        if text[pos] == "'":
            arg, pos = _parse_text(text, pos + 1, inside=True)
            if pos >= len(text):
                raise CliError(f"Unterminated quote in substitution '$({name} ...' of '{text}'")
            args.append(arg)
            pos += 1
            continue
        arg: list[str | Subst] = []
        buf = ""
        while pos < len(text) and text[pos] not in " )":
            if text.startswith("$(", pos):
                if buf:
                    arg.append(buf)
                    buf = ""
                sub, pos = _parse_subst(text, pos)
                arg.append(sub)
            else:
                buf += text[pos]
                pos += 1
        if buf:
            arg.append(buf)
        args.append(arg)


_EVAL_BUILTINS = {
    name: getattr(__builtins__, name, None)
    if not isinstance(__builtins__, dict)
    else __builtins__[name]
    for name in (
        "float",
        "int",
        "str",
        "bool",
        "abs",
        "min",
        "max",
        "round",
        "len",
        "True",
        "False",
        "None",
    )
}


def evaluate(text: str, ctx: Context) -> str:
    """``text`` with every substitution replaced; CliError names the failing one."""
    return _join(parse(text), ctx, text)


def evaluate_parts(parts: list[str | Subst], ctx: Context, where: str) -> str:
    """Already parsed text (``parse``) with its substitutions replaced."""
    return _join(parts, ctx, where)


def _join(parts: list[str | Subst], ctx: Context, where: str) -> str:
    return "".join(p if isinstance(p, str) else _apply(p, ctx, where) for p in parts)


def _apply(sub: Subst, ctx: Context, where: str) -> str:
    args = [_join(a, ctx, where) for a in sub.args]
    n = sub.name

    def need(lo: int, hi: int) -> None:
        if not lo <= len(args) <= hi:
            count = str(lo) if lo == hi else f"{lo} to {hi}"
            raise CliError(
                f"Substitution '$({n} ...)' in '{where}' takes {count} argument(s), "
                f"got {len(args)}: {args}"
            )

    if n == "var":
        need(1, 1)
        if args[0] not in ctx.variables:
            known = ", ".join(sorted(ctx.variables)) or "none"
            raise CliError(
                f"Launch argument '{args[0]}' used in '{where}' has no value: "
                f"declare it with 'arg:' (with a default) or pass "
                f"{args[0]}:=<value>; arguments with a value: {known}"
            )
        return ctx.variables[args[0]]
    if n in ("env", "optenv"):
        need(1, 2)
        if args[0] in os.environ:
            return os.environ[args[0]]
        if len(args) == 2:
            return args[1]
        if n == "optenv":
            return ""
        raise CliError(
            f"Environment variable '{args[0]}' used in '{where}' is not set "
            "(give a default: $(env NAME default))"
        )
    if n in ("find-pkg-share", "find-pkg-prefix"):
        need(1, 1)
        return str(
            ament.package_share(args[0])
            if n == "find-pkg-share"
            else ament.package_prefix(args[0])
        )
    if n in ("dirname", "filename"):
        need(0, 0)
        if ctx.path is None:
            raise CliError(f"$({n}) in '{where}' needs a launch file")
        return str(ctx.path.parent if n == "dirname" else ctx.path)
    if n == "anon":
        need(1, 1)
        return ctx.anon.setdefault(args[0], f"{args[0]}_{uuid.uuid4().hex[:12]}")
    if n == "eval":
        need(1, 1)
        # The real $(eval) is Python eval with math's names (and Python's builtins, which eval
        # adds itself); the value converters and comparisons a launch file needs are offered.
        scope = {k: getattr(math, k) for k in dir(math) if not k.startswith("_")}
        try:
            return str(eval(args[0], {"__builtins__": _EVAL_BUILTINS}, scope))  # noqa: S307
        except Exception as exc:
            raise CliError(f"$(eval '{args[0]}') in '{where}' failed: {exc}") from None
    raise CliError(
        f"Unknown substitution '$({n} ...)' in '{where}'; supported: " + ", ".join(SUPPORTED)
    )


def to_bool(text: str, where: str) -> bool:
    low = text.strip().lower()
    if low in ("true", "1"):
        return True
    if low in ("false", "0"):
        return False
    raise CliError(f"'{where}' = '{text}' is not a boolean; allowed: true, false, 1, 0")
