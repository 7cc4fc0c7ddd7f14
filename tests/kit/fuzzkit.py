"""Mutations of JSON documents and text lines for the fuzz suites, driven by a hypothesis Random.

Each mutation is what a person editing a file by hand (or a broken exporter) might produce:
values of the wrong type or size, keys deleted, features duplicated, rings reordered, nesting
beyond any parser's depth, text cut short.
"""

from __future__ import annotations

import copy
import json
import random
from typing import Any

DEEP = "__DEEP_NESTING__"  # replaced in the text by 100 000 nested lists

ODD_VALUES: list[Any] = [
    10**400,
    -(10**400),
    float("nan"),
    float("inf"),
    float("-inf"),
    1e308,
    -1e308,
    0,
    -1,
    0.5,
    2**63,
    "",
    "x",
    "12",
    None,
    True,
    [],
    {},
    [0],
    [1, 2, 3, 4, 5, 6, 7, 8],
    {"a": 1},
    DEEP,
    "é\u202e\x00" * 5,
    "n" * 5000,
]


def leaves(doc: Any, path: tuple = ()) -> list[tuple]:
    """Paths to every value in a JSON document (containers included)."""
    out = [path]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += leaves(v, (*path, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += leaves(v, (*path, i))
    return out


def get(doc: Any, path: tuple) -> Any:
    for k in path:
        doc = doc[k]
    return doc


def put(doc: Any, path: tuple, value: Any) -> Any:
    if not path:
        return value
    get(doc, path[:-1])[path[-1]] = value
    return doc


def mutate_json(doc: Any, rnd: random.Random, count: int) -> str:
    """`count` mutations of a copy of `doc`, serialised (NaN, Infinity and huge ints as written)."""
    doc = copy.deepcopy(doc)
    for _ in range(count):
        paths = leaves(doc)
        path = rnd.choice(paths)
        op = rnd.randrange(9)
        target = get(doc, path)
        if op <= 2:  # a value of another type or size
            doc = put(doc, path, copy.deepcopy(rnd.choice(ODD_VALUES)))
        elif op == 3 and path:  # delete a key or an element
            parent = get(doc, path[:-1])
            del parent[path[-1]]
        elif op == 4 and isinstance(target, list) and target:  # duplicate an element
            target.insert(rnd.randrange(len(target) + 1), copy.deepcopy(rnd.choice(target)))
        elif op == 5 and isinstance(target, list) and len(target) > 1:  # reorder
            rnd.shuffle(target)
        elif op == 6 and isinstance(target, int | float) and not isinstance(target, bool):  # nudge a number
            if abs(target) < 1e300:  # (not the 400-digit integers: they do not add to floats)
                doc = put(doc, path, target + rnd.choice([1e-9, -1e-4, 1e-4, 0.01, -1.0, 180.0, 360.0]))
        elif (
            op == 7
            and isinstance(target, list)
            and len(target) >= 2
            and all(isinstance(v, int | float) for v in target[:2])
        ):  # swap a position's lon and lat
            target[0], target[1] = target[1], target[0]
        elif op == 8 and isinstance(target, dict) and "name" in target:  # the name of another
            names = [get(doc, p) for p in leaves(doc) if p and p[-1] == "name"]
            target["name"] = rnd.choice(names) if names else "P1"
    text = json.dumps(doc)
    if DEEP in text:
        text = text.replace(json.dumps(DEEP), "[" * 100_000 + "]" * 100_000, 1)
    if rnd.random() < 0.05:
        text = text[: rnd.randrange(len(text))]  # cut short
    return text


ODD_TOKENS = [
    "nan",
    "inf",
    "-inf",
    "1e400",
    "9" * 400,
    "",
    "x",
    "-1",
    "0",
    "99999",
    "99",
    "65536",
    "3.5",
    "1e39",
]


def mutate_lines(text: str, rnd: random.Random, count: int, sep: str = "\t") -> str:
    """`count` edits of a line-oriented file: a column replaced, a line dropped or repeated."""
    lines = text.splitlines()
    for _ in range(count):
        if not lines:
            break
        k = rnd.randrange(len(lines))
        op = rnd.randrange(5)
        if op <= 2:
            cols = lines[k].split(sep)
            cols[rnd.randrange(len(cols))] = rnd.choice(ODD_TOKENS)
            lines[k] = sep.join(cols)
        elif op == 3:
            del lines[k]
        else:
            lines.insert(k, lines[rnd.randrange(len(lines))])
    out = "\n".join(lines) + "\n"
    if rnd.random() < 0.05:
        out = out.replace("\t", " ")
    return out
