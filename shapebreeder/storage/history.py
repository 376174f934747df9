"""A generation's engine state stored as a difference from the next generation's.

The current generation of an evolution is stored whole (every step reads it).  When
the next one is written, the one before becomes a *reverse delta*: what it takes to
rebuild it from its successor.  Consecutive generations share most of their node
table and population, so the delta is a few kilobytes where the whole state is
tens (docs/deploy.md has the figures).

The delta knows the state's JSON layout (evolution/state.py: ``nodes``, a node
table whose entries point at earlier entries by index; ``population`` ids and
roots; an append-only ``history``) but trusts none of it: ``encode`` decodes what
it made and returns None unless that gives back exactly the state it was given,
and then the caller stores the state whole.

Node tables are renumbered between generations (each keeps only what its
population reaches), so old entries are matched to new ones by content: an entry
is the same node as a new one when its name matches and its children are the same
nodes.  Matched entries come in runs of consecutive new indices; the rest are
written in columns (names, children as distances back, constants), which
compress far better than the table's JSON.
"""

from __future__ import annotations

import json
import lzma
from typing import Any

DELTA_FORMAT = 1
# LZMA2 (smaller than zlib here) at preset 1, with a 256 KB window instead of 8 MB: a
# delta's JSON is far smaller, and the big window's setup was a quarter of the time.
# Preset 6 made deltas 8 % smaller (3.39 against 3.68 kB) at three times the time
# (2.2 against 0.7 ms a step).  Deltas written at either read back with one decoder:
# its window may be larger than the encoder's, never smaller.
_ENCODE = [{"id": lzma.FILTER_LZMA2, "preset": 1, "dict_size": 1 << 18}]
_DECODE = [{"id": lzma.FILTER_LZMA2, "preset": 6}]


def _compress(raw: dict) -> bytes:
    return lzma.compress(json.dumps(raw, separators=(",", ":")).encode(), format=lzma.FORMAT_RAW, filters=_ENCODE)


def _decompress(blob: bytes) -> dict:
    try:
        return json.loads(lzma.decompress(blob, format=lzma.FORMAT_RAW, filters=_DECODE))
    except lzma.LZMAError as error:
        raise ValueError(f"not a state delta: {error}") from None


def _nodes_delta(old: list, new: list) -> tuple[dict, list]:
    index: dict = {}
    for position, entry in enumerate(new):
        index.setdefault(tuple(entry) if type(entry) is list else (type(entry).__name__, entry), position)
    # matched[k]: the new index of old entry k, or -1 (written out).
    matched: list[int] = []
    for entry in old:
        if type(entry) is list:
            key = [entry[0]]
            for child in entry[1:]:
                found = matched[child] if type(child) is int and 0 <= child < len(matched) else -1
                if found < 0:
                    key = None
                    break
                key.append(found)
            found = -1 if key is None else index.get(tuple(key), -1)
        else:
            found = index.get((type(entry).__name__, entry), -1)  # 1 and 1.0 stay apart
        matched.append(found)
    # runs: [jump, copied, written, ...]: a copied run takes consecutive new
    # entries from where the last one ended + jump.  A written entry's child is
    # a distance back (> 0) to a written one, or -1 - its new index if copied:
    # children that point at the same copied node then read the same.
    runs: list[int] = []
    names: list[str] = []
    arity: list[int] = []
    codes: dict[str, int] = {}
    ops: list[int] = []
    children: list[int] = []
    leaves: list[Any] = []
    end = position = 0
    count = len(old)
    while position < count:
        first = matched[position]
        start = position
        if first >= 0:
            position += 1
            while position < count and matched[position] == first + (position - start):
                position += 1
            runs += [first - end, position - start]
            end = first + (position - start)
        else:
            runs += [0, 0]
        written = position
        while position < count and matched[position] < 0:
            entry = old[position]
            if type(entry) is list:
                name = entry[0]
                for child in entry[1:]:
                    target = matched[child]
                    children.append(position - child if target < 0 else -1 - target)
            elif type(entry) is str:
                name = entry
            else:
                name = ""
                leaves.append(entry)
            code = codes.get(name)
            if code is None:
                code = codes[name] = len(names)
                names.append(name)
                arity.append(len(entry) - 1 if type(entry) is list else 0)
            ops.append(code)
            position += 1
        runs.append(position - written)
    return {"runs": runs, "names": names, "arity": arity, "ops": ops, "children": children, "leaves": leaves}, matched


def _nodes_restore(raw: dict, new: list, new_to_old: list[int]) -> list:
    runs, names, arity = raw["runs"], raw["names"], raw["arity"]
    ops, children, leaves = raw["ops"], raw["children"], raw["leaves"]
    out: list = []
    append = out.append
    end = op_at = child_at = leaf_at = 0
    for k in range(0, len(runs), 3):
        start = end + runs[k]
        end = start + runs[k + 1]
        # A copied entry's children are new indices: back to the old ones.
        for entry in new[start:end]:
            if type(entry) is not list:
                append(entry)
            elif len(entry) == 3:
                append([entry[0], new_to_old[entry[1]], new_to_old[entry[2]]])
            elif len(entry) == 2:
                append([entry[0], new_to_old[entry[1]]])
            else:
                append([entry[0], *[new_to_old[c] for c in entry[1:]]])
        for op in ops[op_at : op_at + runs[k + 2]]:
            name, count = names[op], arity[op]
            if count:
                position = len(out)
                entry = [name]
                for child in children[child_at : child_at + count]:
                    entry.append(position - child if child > 0 else new_to_old[-1 - child])
                child_at += count
                append(entry)
            elif name == "":
                append(leaves[leaf_at])
                leaf_at += 1
            else:
                append(name)
        op_at += runs[k + 2]
    return out


def _population_delta(old: dict, new: dict, matched: list[int]) -> dict:
    where = dict(zip(new["ids"], new["roots"]))
    roots = []
    for ident, member in zip(old["ids"], old["roots"]):
        same = where.get(ident) == [matched[r] for r in member]
        roots.append(None if same else member)
    return {"ids": old["ids"], "roots": roots}


def _population_restore(raw: dict, new: dict, new_to_old: list[int]) -> dict:
    where = dict(zip(new["ids"], new["roots"]))
    roots = [[new_to_old[r] for r in where[i]] if member is None else member for i, member in zip(raw["ids"], raw["roots"])]
    return {"ids": raw["ids"], "roots": roots}


def encode(old: dict, new: dict) -> bytes | None:
    """``old`` as a delta from ``new``, or None if it does not read back exactly
    (then store ``old`` whole)."""
    try:
        blob = _encode(old, new)
        return blob if decode(blob, new) == old else None
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, StopIteration, RecursionError):
        return None


def _encode(old: dict, new: dict) -> bytes:
    out: dict = {"delta": DELTA_FORMAT, "same": [], "keys": list(old)}
    mapping: list[int] = []
    if type(old.get("nodes")) is list and type(new.get("nodes")) is list:
        out["nodes"], mapping = _nodes_delta(old["nodes"], new["nodes"])
    for key, value in old.items():
        if key == "nodes" and "nodes" in out:
            continue
        if key in new and new[key] == value:
            out["same"].append(key)
        elif key == "population" and "nodes" in out and isinstance(new.get(key), dict):
            out["population"] = _population_delta(value, new[key], mapping)
        elif key == "history" and type(value) is list and type(new.get(key)) is list \
                and new[key][: len(value)] == value:
            out["history"] = {"prefix": len(value)}
        else:
            out.setdefault("whole", {})[key] = value
    return _compress(out)


def decode(blob: bytes, new: dict) -> dict:
    """The state ``encode(old, new)`` was made from, given ``new``."""
    raw = _decompress(blob)
    if raw.get("delta") != DELTA_FORMAT:
        raise ValueError("not a state delta")
    whole = raw.get("whole", {})
    same = set(raw["same"])
    old: dict = {}
    new_to_old: list[int] | None = None
    for key in raw["keys"]:
        if key in same:
            old[key] = new[key]
        elif key in whole:
            old[key] = whole[key]
        elif key == "nodes":
            new_to_old = _new_to_old(raw["nodes"]["runs"], len(new["nodes"]))
            old[key] = _nodes_restore(raw["nodes"], new["nodes"], new_to_old)
        elif key == "population":
            if new_to_old is None:
                raise ValueError("a population delta needs the nodes' delta")
            old[key] = _population_restore(raw["population"], new["population"], new_to_old)
        elif key == "history":
            old[key] = new[key][: raw["history"]["prefix"]]
        else:
            raise ValueError(f"delta has no {key!r}")
    return old


def _new_to_old(runs: list[int], count: int) -> list[int]:
    """Which old entry each copied new entry became (-1: none)."""
    out = [-1] * count
    end = position = 0
    for k in range(0, len(runs), 3):
        jump, copied, written = runs[k : k + 3]
        start = end + jump
        out[start : start + copied] = range(position, position + copied)
        end = start + copied
        position += copied + written
    return out
