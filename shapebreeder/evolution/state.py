"""One evolution's whole state, and its JSON form (the server keeps nothing else).

The population's trees are stored as one shared node table (``nodes``, see
forest.py) and each individual as the ids of its roots: offspring share most of
their subtrees, so this is several times smaller than one nested array per tree
and reads back without re-hashing every node.  ``Individual.genome`` gives the
usual nested-array genome.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from typing import Any

from ..expr.tree import Genome
from .behaviour import Member
from .errors import InvalidParams, InvalidState
from .forest import Forest
from .params import Params

FORMAT = 1


@dataclass(frozen=True)
class Individual:
    """One member of the population; ``id`` is unique within its evolution."""

    id: str
    genome: Genome

    def to_json(self) -> dict:
        return {"id": self.id, "genome": self.genome.to_json()}


@dataclass(frozen=True)
class Round:
    """One past step as the person saw it: what they picked, and the rest shown."""

    picks: tuple[Member, ...]
    others: tuple[Member, ...]
    # Of the others, those the person marked "not like this" (negative evidence).
    rejected: tuple[Member, ...] = ()

    def members(self) -> tuple[Member, ...]:
        return self.picks + self.others


@dataclass
class State:
    """Everything a step needs.  Treat as immutable: start/step/seed return new ones."""

    params: Params
    generation: int
    forest: Forest
    ids: list[str]
    members: list[Member]
    shown_ids: list[str]
    # The seed of the next call's generator (engine.py), or, in states stored
    # before that, the whole ``random.Random`` state.
    random_state: int | tuple
    next_id: int
    pending_seeds: list[str] = field(default_factory=list)
    history: list[dict] = field(default_factory=list)
    # What strategies that learn from the picks remember (strategies.py): the
    # step size, and the last few rounds, newest last.  Older states have none.
    step_size: float | None = None
    rounds: list[Round] = field(default_factory=list)
    # Strategies that simplify (strategies.py) simplify a member when it is first
    # bred from or shown, not when it is born: nodes from this id on belong only
    # to members not simplified yet (the node table lists the others' first).
    # None: every member is as simplified as it will be (older states, the paper's GA).
    unsimplified_from: int | None = None

    # --- reading ----------------------------------------------------------------

    def index_of(self, ident: str) -> int | None:
        try:
            return self.ids.index(ident)
        except ValueError:
            return None

    def individual(self, ident: str) -> Individual:
        index = self.ids.index(ident)
        return Individual(ident, Genome(self.params.mode, tuple(self.forest.tree(r) for r in self.members[index])))

    @property
    def shown(self) -> list[Individual]:
        """The individuals on show, picks first."""
        return [self.individual(ident) for ident in self.shown_ids]

    @property
    def population(self) -> list[Individual]:
        return [self.individual(ident) for ident in self.ids]

    # --- JSON -------------------------------------------------------------------

    def to_json(self) -> dict:
        if isinstance(self.random_state, int):
            generator = {"seed": self.random_state}
        else:
            version, internal, gauss = self.random_state
            generator = {"version": version, "internal": list(internal), "gauss": gauss}
        return {
            "format": FORMAT,
            "params": self.params.to_json(),
            "generation": self.generation,
            "nodes": self.forest.to_json(),
            "population": {"ids": list(self.ids), "roots": [list(m) for m in self.members]},
            "shown": list(self.shown_ids),
            "pending_seeds": list(self.pending_seeds),
            "next_id": self.next_id,
            "random": generator,
            "history": [dict(entry) for entry in self.history],
            "guidance": {
                "step_size": self.step_size,
                "rounds": [
                    {"picks": [list(m) for m in r.picks], "others": [list(m) for m in r.others],
                     **({"rejected": [list(m) for m in r.rejected]} if r.rejected else {})}
                    for r in self.rounds
                ],
            },
            **({} if self.unsimplified_from is None else {"unsimplified_from": self.unsimplified_from}),
        }

    @classmethod
    def from_json(cls, raw: Any) -> "State":
        """Read ``to_json`` output back exactly; raise InvalidState if it does not."""
        try:
            return cls._from_json(raw)
        except InvalidState:
            raise
        except InvalidParams as error:
            raise InvalidState(f"stored params: {error}") from None
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as error:
            raise InvalidState(f"stored state does not read back: {type(error).__name__}: {error}"[:200]) from None

    @classmethod
    def _from_json(cls, raw: Any) -> "State":
        if not isinstance(raw, dict) or raw.get("format") != FORMAT:
            raise InvalidState(f"not a format {FORMAT} evolution state")
        params = Params.from_json(raw["params"])
        forest = Forest.from_json(raw["nodes"])
        ids = [str(i) for i in raw["population"]["ids"]]
        width = 3 if params.mode == "axes" else 1
        members = [tuple(roots) for roots in raw["population"]["roots"]]
        flat = [root for member in members for root in member]
        if (
            any(len(member) != width for member in members)
            or {type(root) for root in flat} - {int}
            or (flat and not 0 <= min(flat) <= max(flat) < len(forest))
        ):
            raise InvalidState("population roots do not match the node table")
        if len(ids) != len(members) or len(set(ids)) != len(ids):
            raise InvalidState("population ids do not match its roots")
        known = set(ids)
        shown = [str(i) for i in raw["shown"]]
        pending = [str(i) for i in raw["pending_seeds"]]
        if not known.issuperset(shown) or not known.issuperset(pending):
            raise InvalidState("shown or pending ids are not in the population")
        generator = raw["random"]
        if set(generator) == {"seed"}:
            random_state = generator["seed"]
            if type(random_state) is not int or not 0 <= random_state < 2**63:
                raise InvalidState("random seed must be an integer in [0, 2**63)")
        else:
            random_state = (int(generator["version"]), tuple(int(v) for v in generator["internal"]), generator["gauss"])
            random.Random().setstate(random_state)  # raises on a malformed state
        generation = raw["generation"]
        next_id = raw["next_id"]
        if type(generation) is not int or type(next_id) is not int or generation < 0:
            raise InvalidState("generation and next_id must be integers")
        history = [dict(entry) for entry in raw["history"]]
        guidance = raw.get("guidance") or {}
        step_size = guidance.get("step_size")
        if step_size is not None and (type(step_size) not in (int, float) or not 0 < step_size < 1e3):
            raise InvalidState("guidance step_size must be a positive number")
        rounds = []
        for entry in guidance.get("rounds", []):
            picks, others, rejected = (tuple(_member(roots, width, len(forest)) for roots in entry.get(k, ()))
                                       for k in ("picks", "others", "rejected"))
            if not set(rejected) <= set(others):
                raise InvalidState("a round's rejected cells must be among its others")
            rounds.append(Round(picks, others, rejected))
        unsimplified_from = raw.get("unsimplified_from")
        if unsimplified_from is not None and (type(unsimplified_from) is not int
                                              or not 0 <= unsimplified_from <= len(forest)):  # fmt: skip
            raise InvalidState("unsimplified_from must be a node id (or the node count)")
        return cls(
            params, generation, forest, ids, members, shown, random_state, next_id, pending, history,
            None if step_size is None else float(step_size), rounds, unsimplified_from,
        )  # fmt: skip


def _member(roots: Any, width: int, nodes: int) -> Member:
    if (
        not isinstance(roots, list)
        or len(roots) != width
        or any(type(r) is not int or not 0 <= r < nodes for r in roots)
    ):
        raise InvalidState("guidance roots do not match the node table")
    return tuple(roots)
