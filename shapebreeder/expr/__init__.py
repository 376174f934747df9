"""The expression language: pure, no I/O, no HTTP, no DEAP.  See DESIGN.md."""

from .errors import ExprError, InvalidTree, ParseError
from .parse import parse
from .tree import Genome, Tree, genome_text, to_text, validate_genome, validate_tree

__all__ = [
    "ExprError",
    "Genome",
    "InvalidTree",
    "ParseError",
    "Tree",
    "genome_text",
    "parse",
    "to_text",
    "validate_genome",
    "validate_tree",
]
