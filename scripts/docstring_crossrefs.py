"""Rewrite the docstrings of ``exoopt/`` into the Markdown the API reference renders.

Usage::

    python scripts/docstring_crossrefs.py          # rewrite the files in place
    python scripts/docstring_crossrefs.py --check  # exit 1 (listing the places) if anything would change

What it rewrites, inside docstrings only (idempotent: a second run changes nothing):

- Sphinx roles (``:func:`x```, ``:class:`~a.b.C```, ``:mod:`a.b```, ``:meth:``, ``:attr:``,
  ``:data:``, ``:exc:``, ``:obj:``, ``:const:``) become mkdocstrings cross-references
  ``[`C`][a.b.C]`` when the object they name is shown in the API reference (the ``:::``
  entries of ``docs/api/*.md`` and the public members of the classes there), and plain code
  ``` `x` ``` otherwise (internals, builtins: nothing to link to);
- existing cross-references ``[`x`][a.b.c]`` whose target is no longer shown in the API
  reference (moved or made private) are re-pointed to where the object is shown, or become
  plain code;
- roles in ``#:`` comments become plain code;
- doctest lines (``>>>``) outside a numpy "Examples" section are fenced as ``pycon`` code, so
  Markdown does not read them as nested block quotes.

A name is resolved like Python would in the docstring's module: a full dotted path, else a
name of the module's namespace (or of the enclosing class, for ``:meth:`name```).
"""

from __future__ import annotations

import argparse
import ast
import importlib
import inspect
import itertools
import re
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
ROLE = re.compile(r":(?:py:)?(func|mod|class|meth|attr|data|exc|obj|const):`(~?)([^`]+)`")
WIDTH = 120  # the line length of ruff's configuration
XREF = re.compile(r"\[`([^`\]]+)`\]\[([A-Za-z_][\w.]*)\]")


def documented_objects(api_dir: Path) -> dict[int, str]:
    """``id(object) -> identifier`` of every object the API pages render (and their public members)."""
    sys.path.insert(0, str(ROOT))
    shown: dict[int, str] = {}
    for page in sorted(api_dir.glob("*.md")):
        entries = re.findall(r"^::: ([\w.]+)((?:\n    .*)*)", page.read_text(encoding="utf-8"), flags=re.M)
        for ident, options in entries:
            obj = resolve_path(ident)
            if obj is None:
                raise SystemExit(f"{page}: cannot import {ident}")
            shown.setdefault(id(obj), ident)
            if isinstance(obj, ModuleType):
                if "members: false" in options:
                    continue
                # a whole module: its public names (``__all__``, else those it defines)
                names = getattr(obj, "__all__", None) or [
                    n
                    for n, v in vars(obj).items()
                    if not n.startswith("_") and getattr(v, "__module__", None) == obj.__name__
                ]
                for name in names:
                    member = getattr(obj, name)
                    shown.setdefault(id(member), f"{ident}.{name}")
                    if inspect.isclass(member):
                        add_members(member, f"{ident}.{name}", shown)
                continue
            if inspect.isclass(obj):
                add_members(obj, ident, shown)
    return shown


def add_members(obj: type, ident: str, shown: dict[int, str]) -> None:
    """The public members with a docstring of a class shown at ``ident`` (mkdocstrings shows those)."""
    for name, member in vars(obj).items():
        if name.startswith("_") and name != "__init__":
            continue
        target = getattr(member, "__func__", member)
        if isinstance(target, property):
            target = target.fget
        if (callable(target) or isinstance(member, property)) and getattr(target, "__doc__", None):
            shown.setdefault(id(target), f"{ident}.{name}")


def resolve_path(path: str) -> Any:
    """The object at a dotted path (``a.b.C.m``), or None."""
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj: Any = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def resolve_in(module: ModuleType, cls: str | None, name: str) -> Any:
    """The object ``name`` means in ``module`` (inside class ``cls``)."""
    if name.startswith("exoopt"):
        return resolve_path(name)
    scopes: list[Any] = []
    if cls is not None and hasattr(module, cls.split(".")[0]):
        owner: Any = module
        try:
            for attr in cls.split("."):
                owner = getattr(owner, attr)
            scopes.append(owner)
        except AttributeError:
            pass
    scopes.append(module)
    parts = name.split(".")
    for scope in scopes:
        obj: Any = scope
        try:
            for attr in parts:
                obj = getattr(obj, attr)
        except AttributeError:
            continue
        return obj
    sub = resolve_path(f"{module.__name__}.{name}")  # a submodule named relative to a package
    if sub is not None:
        return sub
    return resolve_path(name)


def shown_id(obj: Any, shown: dict[int, str]) -> str | None:
    if obj is None:
        return None
    target = getattr(obj, "__func__", obj)
    if isinstance(target, property):
        target = target.fget
    return shown.get(id(target))


def docstring_spans(source: str) -> list[tuple[int, int, str | None]]:
    """``(start, end, enclosing class)`` character spans of every docstring in ``source``."""
    tree = ast.parse(source)
    offsets = [0]
    for line in source.splitlines(keepends=True):
        offsets.append(offsets[-1] + len(line))
    spans: list[tuple[int, int, str | None]] = []

    def visit(node: ast.AST, cls: str | None) -> None:
        body = getattr(node, "body", None)
        if (
            isinstance(body, list)
            and body
            and isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
        ):
            first = body[0]
            if (
                isinstance(first, ast.Expr)
                and isinstance(first.value, ast.Constant)
                and isinstance(first.value.value, str)
            ):
                v = first.value
                assert v.end_lineno is not None and v.end_col_offset is not None
                start = offsets[v.lineno - 1] + v.col_offset
                end = offsets[v.end_lineno - 1] + v.end_col_offset
                spans.append((start, end, cls))
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                visit(child, f"{cls}.{child.name}" if cls else child.name)
            elif isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                visit(child, cls)

    visit(tree, None)
    # attribute docstrings (a string right after an assignment) are rendered too
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if not isinstance(body, list):
            continue
        for prev, cur in itertools.pairwise(body):
            if (
                isinstance(prev, ast.Assign | ast.AnnAssign)
                and isinstance(cur, ast.Expr)
                and isinstance(cur.value, ast.Constant)
                and isinstance(cur.value.value, str)
            ):
                v = cur.value
                assert v.end_lineno is not None and v.end_col_offset is not None
                spans.append(
                    (
                        offsets[v.lineno - 1] + v.col_offset,
                        offsets[v.end_lineno - 1] + v.end_col_offset,
                        node.name if isinstance(node, ast.ClassDef) else None,
                    )
                )
    return sorted(set(spans))


def fence_doctests(text: str) -> str:
    """Fence ``>>>`` runs that are not already in a fence or in an "Examples" section."""
    lines = text.split("\n")
    out: list[str] = []
    in_fence = False
    section = ""
    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        if stripped.startswith("```"):
            in_fence = not in_fence
        if i + 1 < len(lines) and lines[i + 1].strip() and set(lines[i + 1].strip()) == {"-"} and stripped:
            section = stripped
        if not in_fence and stripped.startswith(">>>") and section not in ("Examples", "Example"):
            indent = line[: len(line) - len(line.lstrip())]
            out.append(f"{indent}```pycon")
            while i < len(lines) and lines[i].strip() and not lines[i].strip().startswith("```"):
                out.append(lines[i])
                i += 1
            out.append(f"{indent}```")
            continue
        out.append(line)
        i += 1
    return "\n".join(out)


PARAM_LINE = re.compile(r"^\s*\*{0,2}\w[\w, *]*\s:\s")


def break_point(line: str, width: int) -> int | None:
    """The last space before ``width`` outside backticks and brackets, or None."""
    depth, code, best = 0, False, None
    for i, ch in enumerate(line[: width + 1]):
        if ch == "`":
            code = not code
        elif not code and ch in "[(":
            depth += 1
        elif not code and ch in "])":
            depth = max(0, depth - 1)
        elif ch == " " and not code and depth == 0 and line[:i].strip() not in ("", "-", '"""', 'r"""'):
            best = i
    return best


def wrap_long(text: str, first_indent: str, width: int = WIDTH) -> str:
    """Break prose lines that links made longer than ``width`` (the source's line length)."""
    out: list[str] = []
    for n, line in enumerate(text.split("\n")):
        full_indent = first_indent if n == 0 else ""
        while len(full_indent + line) > width and not PARAM_LINE.match(line) and not line.lstrip().startswith("#:"):
            cut = break_point(full_indent + line, width)
            if cut is None:
                break
            cut -= len(full_indent)
            head, line = line[:cut].rstrip(), line[cut + 1 :]
            out.append(head)
            indent = first_indent if n == 0 else head[: len(head) - len(head.lstrip())]
            if head.lstrip().startswith("- "):
                indent += "  "
            line = indent + line.lstrip()
            full_indent = ""
        out.append(line)
    return "\n".join(out)


def rewrite(text: str, module: ModuleType, cls: str | None, shown: dict[int, str]) -> str:
    def role(m: re.Match[str]) -> str:
        kind, tilde, target = m.group(1), m.group(2), m.group(3).strip()
        target = target.rstrip("()")
        ident = shown_id(resolve_in(module, cls, target), shown)
        # the short form only where a link gives the full name; plain code keeps the path
        label = target.split(".")[-1] if (tilde and ident) else target
        if kind in ("func", "meth"):
            label += "()"
        return f"[`{label}`][{ident}]" if ident else f"`{label}`"

    def xref(m: re.Match[str]) -> str:
        label, target = m.group(1), m.group(2)
        ident = shown_id(resolve_path(target), shown)
        return f"[`{label}`][{ident}]" if ident else f"`{label}`"

    text = ROLE.sub(role, text)
    text = XREF.sub(xref, text)
    return fence_doctests(text)


def process(path: Path, shown: dict[int, str]) -> str:
    source = path.read_text(encoding="utf-8")
    rel = path.relative_to(ROOT).with_suffix("")
    # a package's __init__ and __main__ resolve names in the package (importing __main__ would run it)
    name = ".".join(rel.parts[:-1] if rel.name in ("__init__", "__main__") else rel.parts)
    module = importlib.import_module(name)
    pieces: list[str] = []
    last = 0
    for start, end, cls in docstring_spans(source):
        if start < last:
            continue
        pieces.append(source[last:start])
        line_start = source.rfind("\n", 0, start) + 1
        indent = source[line_start:start]
        pieces.append(wrap_long(rewrite(source[start:end], module, cls, shown), indent))
        last = end
    pieces.append(source[last:])
    # ``#:`` comments (Sphinx's attribute documentation, not rendered by mkdocstrings): plain code, no role
    return re.sub(r"^([ \t]*#:.*)$", lambda m: rewrite(m.group(1), module, None, {}), "".join(pieces), flags=re.M)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if a file would change")
    args = parser.parse_args(argv)
    shown = documented_objects(ROOT / "docs" / "api")
    changed = []
    for path in sorted((ROOT / "exoopt").rglob("*.py")):
        new = process(path, shown)
        if new != path.read_text(encoding="utf-8"):
            changed.append(path.relative_to(ROOT))
            if not args.check:
                path.write_text(new, encoding="utf-8")
    for p in changed:
        print(("would rewrite " if args.check else "rewrote ") + str(p))
    return 1 if (args.check and changed) else 0


if __name__ == "__main__":
    raise SystemExit(main())
