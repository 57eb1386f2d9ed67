"""YAML launch files in the real ``ros2 launch`` frontend format -> the processes to start.

Supported tags (a subset of launch / launch_ros, so every file valid here is valid there):
``arg`` (name, default, description), ``let`` (name, value), ``node`` (pkg, exec, name,
namespace, param [{name, value} | {name, param: [...]} | {from}], remap [{from, to}], args,
ros_args, output, respawn, respawn_delay, on_exit, env [{name, value}], exec_name, if/unless),
``executable`` (cmd, name, cwd, output, env, respawn, respawn_delay, on_exit, if/unless),
``group`` (a list, or {scoped, forwarding, children}), ``push-ros-namespace`` (namespace),
``set_env`` (name, value), ``include`` (file, arg [{name, value}]). Unknown keys are errors, as in
the real parser.
"""

from __future__ import annotations

import shlex
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import ament
from .errors import CliError
from .substitutions import Context, evaluate, evaluate_parts, parse, to_bool

_COMMON = {"if", "unless"}
_KEYS = {
    "arg": {"name", "default", "description"},
    "let": {"name", "value"},
    "node": {
        "pkg",
        "exec",
        "name",
        "namespace",
        "param",
        "remap",
        "args",
        "ros_args",
        "output",
        "respawn",
        "respawn_delay",
        "on_exit",
        "env",
        "exec_name",
    },
    "executable": {"cmd", "name", "cwd", "output", "env", "respawn", "respawn_delay", "on_exit"},
    "group": {"scoped", "forwarding", "children"},
    "push-ros-namespace": {"namespace"},
    "set_env": {"name", "value"},
    "include": {"file", "arg"},
}
_ALIASES = {"push_ros_namespace": "push-ros-namespace", "set-env": "set_env"}


@dataclass
class ArgDecl:
    name: str
    default: str | None
    description: str


@dataclass
class ProcessSpec:
    """One process to supervise; ``label`` is the base of its ``[label-N]`` output prefix."""

    label: str
    cmd: list[str]
    env: dict[str, str] = field(default_factory=dict)
    cwd: str | None = None
    respawn: bool = False
    respawn_delay: float = 0.0
    shutdown_on_exit: bool = False


@dataclass
class LaunchDescription:
    args: list[ArgDecl] = field(default_factory=list)
    processes: list[ProcessSpec] = field(default_factory=list)
    # launch's `sigterm_timeout` / `sigkill_timeout` launch configurations (default 5 and 5)
    sigterm_timeout: float = 5.0
    sigkill_timeout: float = 5.0
    temp_files: list[str] = field(default_factory=list)  # parameter files written for nodes

    def remove_temp_files(self) -> None:
        for path in self.temp_files:
            Path(path).unlink(missing_ok=True)
        self.temp_files.clear()


def find_launch_file(pkg: str, name: str) -> Path:
    """``share/<pkg>/**/<name>`` (what the real ros2 launch searches)."""
    share = ament.package_share(pkg)
    hits = sorted(p for p in share.rglob(name) if p.is_file())
    if not hits:
        raise CliError(
            f"File '{name}' was not found in the share directory of package '{pkg}' ({share})"
        )
    if len(hits) > 1:
        raise CliError(
            f"Multiple files named '{name}' in package '{pkg}': " + ", ".join(map(str, hits))
        )
    return hits[0]


def read_entities(path: Path) -> list[dict]:
    if path.suffix not in (".yaml", ".yml"):
        raise CliError(
            f"Launch file '{path}' is not YAML: this ros2 launch reads only YAML "
            "launch files (*.launch.yaml / *.yaml), not Python or XML"
        )
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise CliError(f"Cannot read launch file '{path}': {exc}") from None
    except yaml.YAMLError as exc:
        raise CliError(f"Launch file '{path}' is not valid YAML: {exc}") from None
    if (
        not isinstance(data, dict)
        or set(data) != {"launch"}
        or not isinstance(data["launch"], list)
    ):
        raise CliError(
            f"Launch file '{path}' must have one top-level key 'launch' holding a "
            "list of entities (arg, node, executable, ...)"
        )
    return data["launch"]


def declared_args(path: Path) -> list[ArgDecl]:
    """The top-level ``arg`` entities (for ``--show-args``), without evaluating anything."""
    out = []
    for ent in read_entities(path):
        tag, body = _entity(ent, path)
        if tag == "arg":
            out.append(
                ArgDecl(
                    str(body.get("name")),
                    _opt_str(body.get("default")),
                    str(body.get("description", "")),
                )
            )
    return out


def load(path: Path, cli_args: dict[str, str]) -> LaunchDescription:
    desc = LaunchDescription()
    ctx = Context(dict(cli_args), path.resolve())
    try:
        _Loader(desc).entities(read_entities(path), ctx, namespace="", top=True)
        for key in ("sigterm_timeout", "sigkill_timeout"):
            if key in ctx.variables:
                setattr(desc, key, _seconds(ctx.variables[key], key))
    except BaseException:
        desc.remove_temp_files()
        raise
    return desc


def _seconds(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value >= 0:
        raise CliError(f"Launch configuration {what}='{text}' is not a number of seconds >= 0")
    return value


def split_cmdline(text: str, ctx: Context) -> list[str]:
    """A command line as launch's ``ExecuteProcess._parse_cmdline`` splits it: each literal
    fragment between substitutions is split like a shell (so a quote must close inside it:
    ``echo '$(var x) y'`` is "No closing quotation", as in the real launch); a substitution's
    value is never split and joins the text it touches."""
    args: list[str] = []
    arg: list[str] | None = None
    for part in parse(text):
        if not isinstance(part, str):
            value = evaluate_parts([part], ctx, text)
            arg = [value] if arg is None else arg + [value]
            continue
        try:
            tokens = shlex.split(part)
        except ValueError as exc:
            raise CliError(
                f"Cannot split '{text}' into arguments at the text '{part}': {exc} "
                "(the real launch splits the text between substitutions on its "
                "own: quote inside it, or quote the whole value in YAML)"
            ) from None
        if not tokens:  # only spaces: they separate the arguments around them
            if arg is not None:
                args.append("".join(arg))
                arg = None
            continue
        if part[0].isspace() and arg is not None:
            args.append("".join(arg))
            arg = None
        arg = [tokens[0]] if arg is None else arg + [tokens[0]]
        if len(tokens) > 1:
            args.append("".join(arg))
            args.extend(tokens[1:-1])
            arg = [tokens[-1]]
        if part[-1].isspace():
            args.append("".join(arg))
            arg = None
    if arg is not None:
        args.append("".join(arg))
    return args


def _opt_str(value: Any) -> str | None:
    return None if value is None else _scalar_text(value)


def _scalar_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _entity(ent: Any, path: Path) -> tuple[str, Any]:
    if not isinstance(ent, dict) or len(ent) != 1:
        raise CliError(
            f"In '{path}': every item of 'launch' must be a mapping with one key "
            f"(arg, node, ...), got {ent!r}"
        )
    tag, body = next(iter(ent.items()))
    tag = _ALIASES.get(tag, tag)
    if tag not in _KEYS:
        raise CliError(
            f"In '{path}': unknown launch entity '{tag}'; supported: " + ", ".join(sorted(_KEYS))
        )
    if tag == "group" and isinstance(body, list):
        body = {"children": body}
    if not isinstance(body, dict):
        raise CliError(f"In '{path}': '{tag}' must be a mapping of attributes, got {body!r}")
    unknown = set(body) - _KEYS[tag] - _COMMON
    if unknown:
        raise CliError(
            f"In '{path}': unexpected key(s) {sorted(unknown)} in '{tag}'; "
            f"allowed: {', '.join(sorted(_KEYS[tag] | _COMMON))}"
        )
    return tag, body


class _Loader:
    def __init__(self, desc: LaunchDescription) -> None:
        self.desc = desc
        self.env: dict[str, str] = {}

    def entities(self, ents: list, ctx: Context, namespace: str, top: bool = False) -> None:
        for ent in ents:
            tag, body = _entity(ent, ctx.path)
            try:
                if not self._condition(body, ctx, tag):
                    continue
                if tag == "push-ros-namespace":
                    namespace = _join_ns(namespace, self._text(body, "namespace", ctx, tag))
                else:
                    getattr(self, "_" + tag.replace("-", "_"))(body, ctx, namespace, top)
            except CliError as exc:
                if f"'{ctx.path}'" in str(exc) or "In '" in str(exc):
                    raise
                raise CliError(f"In '{ctx.path}', {tag}: {exc}") from None

    def _text(self, body: dict, key: str, ctx: Context, tag: str, default: Any = ...) -> Any:
        if key not in body or body[key] is None:
            if default is ...:
                raise CliError(f"In '{ctx.path}': '{tag}' needs '{key}'")
            return default
        return evaluate(_scalar_text(body[key]), ctx)

    def _condition(self, body: dict, ctx: Context, tag: str) -> bool:
        if "if" in body and not to_bool(self._text(body, "if", ctx, tag), f"{tag}.if"):
            return False
        return not (
            "unless" in body and to_bool(self._text(body, "unless", ctx, tag), f"{tag}.unless")
        )

    def _arg(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        name = self._text(body, "name", ctx, "arg")
        description = str(body.get("description", "") or "no description given")
        ctx.descriptions[name] = description
        if name in ctx.variables:
            return  # given on the command line (or by an include): it wins over the default
        if "default" in body and body["default"] is not None:
            ctx.variables[name] = self._text(body, "default", ctx, "arg")
            return
        raise CliError(
            f"Required launch argument '{name}' (description: '{description}') "
            f"was not provided: pass {name}:=<value>"
        )

    def _let(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        ctx.variables[self._text(body, "name", ctx, "let")] = self._text(body, "value", ctx, "let")

    def _set_env(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        self.env[self._text(body, "name", ctx, "set_env")] = self._text(
            body, "value", ctx, "set_env"
        )

    def _group(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        children = body.get("children")
        if not isinstance(children, list):
            raise CliError(f"In '{ctx.path}': 'group' needs a list of children")
        scoped = to_bool(self._text(body, "scoped", ctx, "group", "true"), "group.scoped")
        saved_env = dict(self.env)
        inner = ctx.child() if scoped else ctx
        self.entities(children, inner, namespace)
        if scoped:
            self.env = saved_env

    def _include(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        path = Path(self._text(body, "file", ctx, "include"))
        if not path.is_absolute() and ctx.path is not None:
            path = ctx.path.parent / path
        inner = ctx.child(path.resolve())
        for item in body.get("arg") or []:
            if not isinstance(item, dict) or set(item) - {"name", "value"} or "name" not in item:
                raise CliError(
                    f"In '{ctx.path}': include 'arg' items are {{name, value}}, got {item!r}"
                )
            inner.variables[evaluate(str(item["name"]), ctx)] = self._text(
                item, "value", ctx, "include.arg"
            )
        self.entities(read_entities(path), inner, namespace)

    def _env_of(self, body: dict, ctx: Context, tag: str) -> dict[str, str]:
        env = dict(self.env)
        for item in body.get("env") or []:
            if not isinstance(item, dict) or set(item) != {"name", "value"}:
                raise CliError(
                    f"In '{ctx.path}': '{tag}.env' items are {{name, value}}, got {item!r}"
                )
            env[evaluate(str(item["name"]), ctx)] = self._text(item, "value", ctx, tag)
        return env

    def _common(self, body: dict, ctx: Context, tag: str, label: str, cmd: list[str]) -> None:
        on_exit = self._text(body, "on_exit", ctx, tag, "")
        if on_exit not in ("", "shutdown"):
            raise CliError(f"In '{ctx.path}': {tag}.on_exit='{on_exit}'; allowed: shutdown")
        delay = self._text(body, "respawn_delay", ctx, tag, "0")
        try:
            respawn_delay = float(delay)
        except ValueError:
            raise CliError(
                f"In '{ctx.path}': {tag}.respawn_delay='{delay}' is not a number of seconds"
            ) from None
        self.desc.processes.append(
            ProcessSpec(
                label=label,
                cmd=cmd,
                env=self._env_of(body, ctx, tag),
                cwd=self._text(body, "cwd", ctx, tag, None),
                respawn=to_bool(self._text(body, "respawn", ctx, tag, "false"), f"{tag}.respawn"),
                respawn_delay=respawn_delay,
                shutdown_on_exit=on_exit == "shutdown",
            )
        )

    def _executable(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        if body.get("cmd") is None:
            raise CliError(f"In '{ctx.path}': 'executable' needs 'cmd'")
        cmd = split_cmdline(_scalar_text(body["cmd"]), ctx)
        if not cmd:
            raise CliError(f"In '{ctx.path}': executable.cmd is empty")
        label = self._text(body, "name", ctx, "executable", Path(cmd[0]).name)
        self._common(body, ctx, "executable", label, cmd)

    def _node(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        pkg = self._text(body, "pkg", ctx, "node")
        exe = self._text(body, "exec", ctx, "node")
        path = ament.find_executable(pkg, exe)
        remaps = []
        for item in body.get("remap") or []:
            if not isinstance(item, dict) or set(item) != {"from", "to"}:
                raise CliError(f"In '{ctx.path}': node.remap items are {{from, to}}, got {item!r}")
            remaps.append((evaluate(str(item["from"]), ctx), evaluate(str(item["to"]), ctx)))
        ns = self._text(body, "namespace", ctx, "node", "")
        ns = ns if ns.startswith("/") else _join_ns(namespace, ns)
        name = self._text(body, "name", ctx, "node", None)
        # launch_ros's order: executable, args, the node's own ros_args, then launch's
        # --ros-args with name, namespace, parameters in their order, remappings.
        cmd = [str(path)]
        if body.get("args") is not None:
            cmd += split_cmdline(_scalar_text(body["args"]), ctx)
        if body.get("ros_args") is not None:
            cmd += ["--ros-args", *split_cmdline(_scalar_text(body["ros_args"]), ctx)]
        cmd.append("--ros-args")
        if name:
            cmd += ["-r", f"__node:={name}"]
        if ns:
            cmd += ["-r", f"__ns:={ns}"]
        # Name/value parameters go into a parameter file keyed by the node's full name (or
        # /** without a name), as launch_ros writes them; files and these in list order, so
        # that whichever comes later wins, as with the real launch.
        key = (ns.rstrip("/") + "/" + name) if name else "/**"
        for kind, value in self._params(body.get("param") or [], ctx):
            if kind == "file":
                cmd += ["--params-file", value]
            else:
                cmd += ["--params-file", self._params_file(key, value)]
        for src, dst in remaps:
            cmd += ["-r", f"{src}:={dst}"]
        self._common(body, ctx, "node", self._text(body, "exec_name", ctx, "node", exe), cmd)

    def _params_file(self, key: str, params: dict) -> str:
        with tempfile.NamedTemporaryFile(
            "w", prefix="launch_params_", suffix=".yaml", delete=False
        ) as fh:
            yaml.safe_dump({key: {"ros__parameters": params}}, fh, default_flow_style=False)
        self.desc.temp_files.append(fh.name)
        return fh.name

    def _params(self, items: Any, ctx: Context) -> list[tuple[str, Any]]:
        """("file", path) and ("values", nested dict) in the order given; consecutive
        name/value items share one dict."""
        if not isinstance(items, list):
            raise CliError(f"In '{ctx.path}': node.param must be a list, got {items!r}")
        out: list[tuple[str, Any]] = []
        for item in items:
            if isinstance(item, dict) and set(item) == {"from"}:
                params_file = self._text(item, "from", ctx, "param")
                if not Path(params_file).is_file():
                    raise CliError(
                        f"In '{ctx.path}': parameter file '{params_file}' "
                        "(param 'from') does not exist"
                    )
                out.append(("file", params_file))
                continue
            if not out or out[-1][0] != "values":
                out.append(("values", {}))
            self._param_into(item, ctx, out[-1][1])
        return out

    def _param_into(self, item: Any, ctx: Context, into: dict) -> None:
        if isinstance(item, dict) and set(item) == {"name", "value"}:
            name = evaluate(str(item["name"]), ctx)
            into[name] = _param_value(item["value"], ctx, name)
        elif isinstance(item, dict) and set(item) == {"name", "param"}:
            if not isinstance(item["param"], list):
                raise CliError(
                    f"In '{ctx.path}': node.param must be a list, got {item['param']!r}"
                )
            inner = into.setdefault(evaluate(str(item["name"]), ctx), {})
            for sub in item["param"]:
                self._param_into(sub, ctx, inner)
        else:
            raise CliError(
                f"In '{ctx.path}': a node param is {{name, value}}, "
                f"{{name, param: [...]}} or {{from: file}}, got {item!r}"
            )


_SCALARS = (bool, int, float, str)


def _param_value(value: Any, ctx: Context, name: str) -> Any:
    """A parameter's value as launch_ros evaluates it: text (after substitution) is read as
    YAML (``''`` for an empty text), numbers and booleans stay as they are; lists must be
    non-empty and of one type."""
    if isinstance(value, list):
        if (
            value
            and not any(isinstance(v, str) for v in value)
            and {type(v) for v in value} == {int, float}
        ):
            value = [float(v) for v in value]  # as launch_ros: ints among floats are floats
        return _uniform([_param_value(v, ctx, name) for v in value], name)
    if isinstance(value, str):
        text = evaluate(value, ctx)
        if text == "":
            return ""
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            raise CliError(
                f"parameter '{name}': cannot read '{text}' as YAML; quote it to make it a string"
            ) from None
        if isinstance(value, list):
            return _uniform(value, name)
    if type(value) not in _SCALARS:
        raise CliError(
            f"parameter '{name}': allowed value types are bool, int, float, str "
            f"and lists of one of them; got {type(value).__name__} {value!r}"
        )
    return value


def _uniform(items: list, name: str) -> list:
    if (
        not items
        or type(items[0]) not in _SCALARS
        or any(type(i) is not type(items[0]) for i in items)
    ):
        raise CliError(
            f"parameter '{name}': expected a non-empty list with items of one "
            f"type (bool, int, float or str), got {items!r}"
        )
    return items


def _join_ns(base: str, ns: str) -> str:
    parts = [p for p in (base + "/" + ns).split("/") if p]
    return "/" + "/".join(parts) if parts else ""
