"""Trainer YAML files that build on another one.

A file may name a `base: FILE` (a path relative to the file that names it). The base is read
first, and then this file's keys replace the base's. Nested mappings (`ppo:`, `curriculum:`)
are merged key by key; lists and scalars are replaced whole. Bases may have bases of their own.
A variant recipe then holds only what it changes, and the shared recipe is written once.
"""
from __future__ import annotations

import os
from typing import Any, Dict, Tuple

import yaml

BASE_KEY = "base"


def merged(base: Dict[str, Any], override: Dict[str, Any]) -> Dict[str, Any]:
    """base with override's keys replacing its own, nested mappings merged key by key."""
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = value
    return out


def load_config_file(path: str, _chain: Tuple[str, ...] = ()) -> Dict[str, Any]:
    """The file's mapping over its base's (recursively), without the `base` key."""
    real = os.path.realpath(path)
    if real in _chain:
        cycle = " -> ".join((*_chain, real))
        raise ValueError(f"config base cycle: {cycle}")
    try:
        with open(path) as f:
            d = yaml.safe_load(f) or {}
    except FileNotFoundError:
        named_by = f" (the base named by {_chain[-1]})" if _chain else ""
        raise FileNotFoundError(f"config file {path}{named_by} does not exist") from None
    if not isinstance(d, dict):
        raise ValueError(f"config file {path}: expected a mapping of keys, got {type(d).__name__}")
    base = d.pop(BASE_KEY, None)
    if base is None:
        return d
    if not isinstance(base, str):
        raise ValueError(f"config file {path}: '{BASE_KEY}' must be a file path, got {base!r}")
    base_path = os.path.join(os.path.dirname(path), base)
    return merged(load_config_file(base_path, (*_chain, real)), d)
