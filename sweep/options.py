"""Model options from the command line (``--set NAME=VALUE``) and grid files (``[model]``).

One namespace for the user: every field of ``kernel.ModelParams`` and ``kernel.GroupRule``.
Precedence, lowest first: defaults, the grid file's ``[model]`` table, its ``[grid]``
``max_R_D``, ``--set``.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

from kernel import GroupRule, ModelParams, ParameterError
from kernel.params import build, option_table


@dataclass(frozen=True)
class Options:
    """The model parameters and the group rule of a run."""

    model: ModelParams = ModelParams()
    rule: GroupRule = GroupRule()

    def as_dict(self) -> dict[str, Any]:
        """Every option name -> value (model first, then the group rule)."""
        return {**self.model.as_dict(), **self.rule.as_dict()}

    def digest(self) -> str:
        """Short hash of every option value (checkpoints and parts refuse a mismatch)."""
        text = json.dumps(self.as_dict(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def all_option_specs() -> dict[str, dict[str, Any]]:
    """name -> {default, unit, doc, choices, type} for every option."""
    return {**option_table(ModelParams), **option_table(GroupRule)}


def parse_assignments(items: Iterable[str]) -> dict[str, str]:
    """``["N=161", "beta=0"]`` -> ``{"N": "161", "beta": "0"}``; names checked."""
    known = all_option_specs()
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ParameterError(f"--set {item!r}: expected NAME=VALUE")
        if name not in known:
            raise ParameterError(f"--set {item!r}: unknown option {name!r} "
                                 f"(--help lists the options)")
        out[name] = value
    return out


def build_options(*layers: Mapping[str, Any]) -> Options:
    """Options from layers of overrides applied in order (later layers win)."""
    merged: dict[str, Any] = {}
    for layer in layers:
        merged.update(layer)
    model_names = set(option_table(ModelParams))
    rule_names = set(option_table(GroupRule))
    unknown = set(merged) - model_names - rule_names
    if unknown:
        raise ParameterError(f"unknown option {sorted(unknown)[0]!r}")
    model = build(ModelParams, {k: v for k, v in merged.items() if k in model_names})
    rule = build(GroupRule, {k: v for k, v in merged.items() if k in rule_names})
    return Options(model=model, rule=rule)


def describe_options() -> str:
    """Text table of the options, for --help."""
    lines = []
    for name, spec in all_option_specs().items():
        default = spec["default"]
        if isinstance(default, bool):
            default = str(default).lower()
        unit = f" [{spec['unit']}]" if spec["unit"] not in ("", "1") else ""
        choices = f" ({' | '.join(spec['choices'])})" if spec["choices"] else ""
        lines.append(f"  {name} = {default}{unit}{choices}: {spec['doc']}")
    return "\n".join(lines)
