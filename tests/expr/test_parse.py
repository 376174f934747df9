"""Infix text both ways: the printer (tree.to_text) and the parser (parse.parse)."""


import pytest
from hypothesis import given, settings

from shapebreeder.expr import ExprError, ParseError, genome_text, to_text, validate_genome
from shapebreeder.expr.parse import MAX_PARENTHESES, MAX_TEXT_LENGTH, parse
from shapebreeder.expr.tree import MAX_DEPTH, Tree
from strategies import trees, typed_texts


def same(a: Tree, b: Tree) -> bool:
    """Tree equality that also tells -0.0 from 0.0 (== does not)."""
    if isinstance(a, list) or isinstance(b, list):
        return isinstance(a, list) and isinstance(b, list) and len(a) == len(b) and all(map(same, a, b))
    return type(a) is type(b) and repr(a) == repr(b)


# --- printer ------------------------------------------------------------------

PRINTED = [
    (["sin", ["mul", "y", "t"]], "sin(y*t)"),
    (["div", "x", ["add", "x", "z"]], "x/(x + z)"),
    (["sub", "x", ["sub", "y", "z"]], "x - (y - z)"),
    (["sub", ["sub", "x", "y"], "z"], "x - y - z"),
    (["mul", ["neg", "x"], "y"], "-x*y"),
    (["neg", ["mul", "x", "y"]], "-(x*y)"),
    (["sub", "x", -0.5], "x - -0.5"),
    (["mul", ["sin", "x"], ["sin", "y"]], "sin(x)*sin(y)"),
    (["sin", ["cos", ["sub", "z", "y"]]], "sin(cos(z - y))"),
    (["add", ["mul", "x", "y"], "z"], "x*y + z"),
    (["mul", ["add", "x", "y"], "z"], "(x + y)*z"),
    (["div", ["div", "x", "y"], "z"], "x/y/z"),
    (["div", "x", ["mul", "y", "z"]], "x/(y*z)"),
    (["div", "x", ["div", "y", "z"]], "x/(y/z)"),
    (["add", "x", ["add", "y", "z"]], "x + (y + z)"),
    (["neg", -0.5], "-(-0.5)"),
    (["neg", 0.5], "-(0.5)"),
    (["neg", ["neg", "x"]], "-(-x)"),
    (["neg", ["sin", "x"]], "-sin(x)"),
    (["mul", -0.5, "x"], "-0.5*x"),
    (["mul", "x", -0.5], "x * -0.5"),
    (["mul", ["neg", "x"], ["neg", "y"]], "-x * -y"),
    (["sub", -0.0, "x"], "-0.0 - x"),
    (["add", "x", 1e-05], "x + 1e-05"),
    (["ceil", 3.0], "ceil(3)"),
    (["log", ["sqrt", "t"]], "log(sqrt(t))"),
    # Products tight, sums spaced (PEP 8, sympy); a negative right operand keeps its spaces.
    (["add", ["mul", 0.3, ["sin", "x"]], ["div", ["mul", "z", "z"], 2.0]], "0.3*sin(x) + z*z/2"),
    (["div", "x", ["neg", "y"]], "x / -y"),
]


@pytest.mark.parametrize("tree, text", PRINTED)
def test_printer_uses_the_fewest_parentheses(tree, text):
    assert to_text(tree) == text
    assert same(parse(text), tree)


def test_genome_text_joins_the_axes():
    genome = validate_genome({"mode": "axes", "trees": [["sin", "x"], "y", -0.5]})
    assert genome_text(genome) == "sin(x); y; -0.5"


# --- parser: what people type -------------------------------------------------

TYPED = [
    ("sin(y * time)", ["sin", ["mul", "y", "t"]]),
    ("sin(y*t)", ["sin", ["mul", "y", "t"]]),
    ("  sin (\ty *\n time )  ", ["sin", ["mul", "y", "t"]]),
    ("x / (x + z)", ["div", "x", ["add", "x", "z"]]),
    ("x/z", ["div", "x", "z"]),
    ("sin(cos(z−y))", ["sin", ["cos", ["sub", "z", "y"]]]),  # U+2212, as the paper prints it
    ("x − −0.5", ["sub", "x", -0.5]),
    ("3.0", 3.0),
    ("-1e-3", -1e-3),
    ("-1E-3", -1e-3),
    (".5", 0.5),
    ("5.", 5.0),
    ("2.5e2", 250.0),
    ("1e+2", 100.0),
    ("-x", ["neg", "x"]),
    ("--x", ["neg", ["neg", "x"]]),
    ("- 2", -2.0),
    ("-(2)", ["neg", 2.0]),
    ("-2 * x", ["mul", -2.0, "x"]),
    ("x - y - z", ["sub", ["sub", "x", "y"], "z"]),
    ("x - y * z", ["sub", "x", ["mul", "y", "z"]]),
    ("x * y - z", ["sub", ["mul", "x", "y"], "z"]),
    ("((x))", "x"),
    ("add(x, y)", ["add", "x", "y"]),
    ("neg(x)", ["neg", "x"]),
    ("sqrt(t)", ["sqrt", "t"]),
    ("floor(x) + ceil(y)", ["add", ["floor", "x"], ["ceil", "y"]]),
    ("log(time)", ["log", "t"]),
]


@pytest.mark.parametrize("text, tree", TYPED)
def test_parser_reads_what_people_type(text, tree):
    assert same(parse(text), tree)


@pytest.mark.parametrize(
    "text, position, words",
    [
        ("sin(", 4, ["end of text"]),
        ("x +", 3, ["end of text"]),
        ("foo(x)", 0, ["unknown function 'foo'"]),
        ("2 ** 3", 2, ["no power operator"]),
        ("x ^ 2", 2, ["no power operator"]),
        ("x y", 2, ["unexpected 'y'"]),
        ("", 0, ["end of text"]),
        ("   ", 3, ["end of text"]),
        ("sin x", 0, ["'sin' needs its arguments in parentheses"]),
        ("(x", 2, ["expected ')'", "end of text"]),
        ("x)", 1, ["unexpected ')'"]),
        ("sin(x, y)", 0, ["sin takes 1 argument(s), got 2"]),
        ("add(x)", 0, ["add takes 2 argument(s), got 1"]),
        ("w + 1", 0, ["unknown name 'w'", "x, y, z, t"]),
        ("x $ y", 2, ["unexpected character '$'"]),
        ("x + ٣", 4, ["unexpected character"]),  # a non-ASCII digit
        ("sin()", 4, ["found ')'"]),
        ("x + 1e400", 4, ["number 1e400 is outside"]),
        ("x * -2000000", 5, ["outside"]),
        ("+x", 0, ["found '+'"]),
        ("x + * y", 4, ["found '*'"]),
        ("1e", 1, ["unexpected 'e'"]),
    ],
)
def test_bad_text_says_where(text, position, words):
    with pytest.raises(ParseError) as caught:
        parse(text)
    error = caught.value
    assert error.position == position, str(error)
    assert f"(at character {position + 1})" in str(error)
    for word in words:
        assert word in str(error), str(error)


@pytest.mark.parametrize(
    "text, words",
    [
        ("(" * 10_000 + "x" + ")" * 10_000, ["longer than"]),
        ("(" * 4_000 + "x" + ")" * 4_000, [f"more than {MAX_PARENTHESES} nested parentheses"]),
        ("-" * 5_000 + "x", [f"deeper than {MAX_DEPTH}"]),
        ("sin(" * 1_000 + "x" + ")" * 1_000, [f"deeper than {MAX_DEPTH}"]),
        ("x * (" * 1_000 + "x" + ")" * 1_000, [f"deeper than {MAX_DEPTH}"]),
        ("x" * (MAX_TEXT_LENGTH + 1), ["longer than"]),
    ],
)
def test_nesting_bombs_are_parse_errors_not_recursion(text, words):
    # A ParseError, not a RecursionError: the limits are checked as the parser descends.
    with pytest.raises(ParseError) as caught:
        parse(text)
    for word in words:
        assert word in str(caught.value)


def test_a_long_flat_chain_says_where_and_how_to_group_it():
    # Left-nested chains cost the parser a loop, not recursion; past the depth limit
    # the operator that crosses it is named, with what to do.
    assert parse("x" + " + x" * MAX_DEPTH) is not None
    for operator in ("+", "*"):
        text = "x" + f" {operator} x" * 2_000
        with pytest.raises(ParseError) as caught:
            parse(text)
        assert f"deeper than {MAX_DEPTH}" in str(caught.value) and "(a + b) + (c + d)" in str(caught.value)
        assert caught.value.position == 2 + 4 * MAX_DEPTH, "at the operator past the limit"
    grouped = " + ".join("(" + " + ".join(["x"] * 4) + ")" for _ in range(4))
    assert parse(grouped) is not None, "the same sixteen terms grouped are fine"


def test_an_expression_deeper_than_the_limit_is_refused_either_way():
    ok = "sin(" * MAX_DEPTH + "x" + ")" * MAX_DEPTH
    assert parse(ok) is not None
    with pytest.raises(ExprError):
        parse("sin(" + ok + ")")


def test_non_text_is_a_parse_error():
    with pytest.raises(ParseError):
        parse(["sin", "x"])


def test_parse_never_evaluates_python():
    with pytest.raises(ParseError):
        parse("__import__('os').system('true')")


# --- round trips ----------------------------------------------------------------


@settings(deadline=None)
@given(trees(6))
def test_printed_trees_parse_back_to_themselves(tree):
    assert same(parse(to_text(tree)), tree)


@settings(deadline=None)
@given(trees(6))
def test_text_tree_text_tree_is_the_identity(tree):
    text = to_text(tree)
    again = parse(text)
    assert to_text(again) == text
    assert same(parse(to_text(again)), again)


@settings(deadline=None)
@given(typed_texts())
def test_typed_text_reads_as_its_tree_and_survives_the_round_trip(case):
    tree, text = case
    parsed = parse(text)
    assert same(parsed, tree), text
    assert same(parse(to_text(parsed)), parsed)
