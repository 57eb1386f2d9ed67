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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import ament
from .errors import CliError
from .ros_args import build_ros_args
from .substitutions import Context, evaluate, to_bool

_COMMON = {"if", "unless"}
_KEYS = {
    "arg": {"name", "default", "description"},
    "let": {"name", "value"},
    "node": {"pkg", "exec", "name", "namespace", "param", "remap", "args", "ros_args", "output",
             "respawn", "respawn_delay", "on_exit", "env", "exec_name"},
    "executable": {"cmd", "name", "cwd", "output", "env", "respawn", "respawn_delay",
                   "on_exit"},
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


def find_launch_file(pkg: str, name: str) -> Path:
    """``share/<pkg>/**/<name>`` (what the real ros2 launch searches)."""
    share = ament.package_share(pkg)
    hits = sorted(p for p in share.rglob(name) if p.is_file())
    if not hits:
        raise CliError(f"File '{name}' was not found in the share directory of package "
                       f"'{pkg}' ({share})")
    if len(hits) > 1:
        raise CliError(f"Multiple files named '{name}' in package '{pkg}': "
                       + ", ".join(map(str, hits)))
    return hits[0]


def read_entities(path: Path) -> list[dict]:
    if path.suffix not in (".yaml", ".yml"):
        raise CliError(f"Launch file '{path}' is not YAML: this ros2 launch reads only YAML "
                       "launch files (*.launch.yaml / *.yaml), not Python or XML")
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise CliError(f"Cannot read launch file '{path}': {exc}") from None
    except yaml.YAMLError as exc:
        raise CliError(f"Launch file '{path}' is not valid YAML: {exc}") from None
    if not isinstance(data, dict) or set(data) != {"launch"} or \
            not isinstance(data["launch"], list):
        raise CliError(f"Launch file '{path}' must have one top-level key 'launch' holding a "
                       "list of entities (arg, node, executable, ...)")
    return data["launch"]


def declared_args(path: Path) -> list[ArgDecl]:
    """The top-level ``arg`` entities (for ``--show-args``), without evaluating anything."""
    out = []
    for ent in read_entities(path):
        tag, body = _entity(ent, path)
        if tag == "arg":
            out.append(ArgDecl(str(body.get("name")), _opt_str(body.get("default")),
                               str(body.get("description", ""))))
    return out


def load(path: Path, cli_args: dict[str, str]) -> LaunchDescription:
    desc = LaunchDescription()
    ctx = Context(dict(cli_args), path.resolve())
    _Loader(desc).entities(read_entities(path), ctx, namespace="", top=True)
    return desc


def _opt_str(value: Any) -> str | None:
    return None if value is None else _scalar_text(value)


def _scalar_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _entity(ent: Any, path: Path) -> tuple[str, Any]:
    if not isinstance(ent, dict) or len(ent) != 1:
        raise CliError(f"In '{path}': every item of 'launch' must be a mapping with one key "
                       f"(arg, node, ...), got {ent!r}")
    tag, body = next(iter(ent.items()))
    tag = _ALIASES.get(tag, tag)
    if tag not in _KEYS:
        raise CliError(f"In '{path}': unknown launch entity '{tag}'; supported: "
                       + ", ".join(sorted(_KEYS)))
    if tag == "group" and isinstance(body, list):
        body = {"children": body}
    if not isinstance(body, dict):
        raise CliError(f"In '{path}': '{tag}' must be a mapping of attributes, got {body!r}")
    unknown = set(body) - _KEYS[tag] - _COMMON
    if unknown:
        raise CliError(f"In '{path}': unexpected key(s) {sorted(unknown)} in '{tag}'; "
                       f"allowed: {', '.join(sorted(_KEYS[tag] | _COMMON))}")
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
        return not ("unless" in body and to_bool(self._text(body, "unless", ctx, tag),
                                                  f"{tag}.unless"))

    def _arg(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        name = self._text(body, "name", ctx, "arg")
        description = str(body.get("description", "") or "no description given")
        ctx.descriptions[name] = description
        if name in ctx.variables:
            return  # given on the command line (or by an include): it wins over the default
        if "default" in body and body["default"] is not None:
            ctx.variables[name] = self._text(body, "default", ctx, "arg")
            return
        raise CliError(f"Required launch argument '{name}' (description: '{description}') "
                       f"was not provided: pass {name}:=<value>")

    def _let(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        ctx.variables[self._text(body, "name", ctx, "let")] = self._text(body, "value", ctx,
                                                                         "let")

    def _set_env(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        self.env[self._text(body, "name", ctx, "set_env")] = self._text(body, "value", ctx,
                                                                        "set_env")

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
                raise CliError(f"In '{ctx.path}': include 'arg' items are {{name, value}}, "
                               f"got {item!r}")
            inner.variables[evaluate(str(item["name"]), ctx)] = self._text(
                item, "value", ctx, "include.arg")
        self.entities(read_entities(path), inner, namespace)

    def _env_of(self, body: dict, ctx: Context, tag: str) -> dict[str, str]:
        env = dict(self.env)
        for item in body.get("env") or []:
            if not isinstance(item, dict) or set(item) != {"name", "value"}:
                raise CliError(f"In '{ctx.path}': '{tag}.env' items are {{name, value}}, "
                               f"got {item!r}")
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
            raise CliError(f"In '{ctx.path}': {tag}.respawn_delay='{delay}' is not a number "
                           "of seconds") from None
        self.desc.processes.append(ProcessSpec(
            label=label, cmd=cmd, env=self._env_of(body, ctx, tag),
            cwd=self._text(body, "cwd", ctx, tag, None),
            respawn=to_bool(self._text(body, "respawn", ctx, tag, "false"), f"{tag}.respawn"),
            respawn_delay=respawn_delay, shutdown_on_exit=on_exit == "shutdown"))

    def _executable(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        cmd = shlex.split(self._text(body, "cmd", ctx, "executable"))
        if not cmd:
            raise CliError(f"In '{ctx.path}': executable.cmd is empty")
        label = self._text(body, "name", ctx, "executable", Path(cmd[0]).name)
        self._common(body, ctx, "executable", label, cmd)

    def _node(self, body: dict, ctx: Context, namespace: str, top: bool) -> None:
        pkg = self._text(body, "pkg", ctx, "node")
        exe = self._text(body, "exec", ctx, "node")
        path = ament.find_executable(pkg, exe)
        params, files = self._params(body.get("param") or [], ctx, "")
        remaps = []
        for item in body.get("remap") or []:
            if not isinstance(item, dict) or set(item) != {"from", "to"}:
                raise CliError(f"In '{ctx.path}': node.remap items are {{from, to}}, "
                               f"got {item!r}")
            remaps.append((evaluate(str(item["from"]), ctx), evaluate(str(item["to"]), ctx)))
        ns = self._text(body, "namespace", ctx, "node", "")
        ns = ns if ns.startswith("/") else _join_ns(namespace, ns)
        cmd = [str(path), *shlex.split(self._text(body, "args", ctx, "node", ""))]
        ros = build_ros_args(params, remaps, files, self._text(body, "name", ctx, "node", None),
                             ns or None)
        extra = shlex.split(self._text(body, "ros_args", ctx, "node", ""))
        cmd += ros + (extra if ros else (["--ros-args", *extra] if extra else []))
        self._common(body, ctx, "node", self._text(body, "exec_name", ctx, "node", exe), cmd)

    def _params(self, items: Any, ctx: Context, prefix: str
                ) -> tuple[list[tuple[str, str]], list[str]]:
        if not isinstance(items, list):
            raise CliError(f"In '{ctx.path}': node.param must be a list, got {items!r}")
        params: list[tuple[str, str]] = []
        files: list[str] = []
        for item in items:
            if isinstance(item, dict) and set(item) == {"from"}:
                params_file = self._text(item, "from", ctx, "param")
                if not Path(params_file).is_file():
                    raise CliError(f"In '{ctx.path}': parameter file '{params_file}' "
                                   "(param 'from') does not exist")
                files.append(params_file)
            elif isinstance(item, dict) and set(item) == {"name", "value"}:
                name = prefix + evaluate(str(item["name"]), ctx)
                params.append((name, _param_value(item["value"], ctx)))
            elif isinstance(item, dict) and set(item) == {"name", "param"}:
                sub, sub_files = self._params(item["param"], ctx,
                                              prefix + evaluate(str(item["name"]), ctx) + ".")
                params += sub
                files += sub_files
            else:
                raise CliError(f"In '{ctx.path}': a node param is {{name, value}}, "
                               f"{{name, param: [...]}} or {{from: file}}, got {item!r}")
        return params, files


def _param_value(value: Any, ctx: Context) -> str:
    """Command-line text for ``-p name:=value``; rcl reads it as YAML, like launch_ros does."""
    if isinstance(value, str):
        return evaluate(value, ctx)
    if isinstance(value, list):
        return "[" + ", ".join(_param_value(v, ctx) if isinstance(v, str) else
                               yaml.safe_dump(v, default_flow_style=True).strip()
                               .removesuffix("...").strip() for v in value) + "]"
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def _join_ns(base: str, ns: str) -> str:
    parts = [p for p in (base + "/" + ns).split("/") if p]
    return "/" + "/".join(parts) if parts else ""
