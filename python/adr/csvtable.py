"""CSV files described by a schema, and the one reader that reads every file against its schema.

A :class:`Schema` lists a file's columns: name, kind (what a field may hold), unit and
constraints, and the rules that tie a row's columns together. The writer formats values with
it (:meth:`Schema.fields`) and :func:`read_table` reads with it, so the two cannot drift apart.

:func:`read_table` reads the same file the same way for every caller. It does not stop at a bad
row: the rows that pass every check are returned, and each row that does not is named in
:attr:`Table.problems` with its line, the column and the field. A caller that needs the file
whole (the task, before it appends to it) calls :meth:`Table.whole`, which raises the first
problem as a ``ValueError`` naming the file and the line; a caller that can work with what is
left (the analysis) uses the rows and reports the problems. Only what leaves no row readable
(an empty file, a header without the columns) raises :class:`FileProblem` at once.

Numbers are parsed by the engine (``adr._core.parse_csv_rows``, one pass over the bytes); a
column is parsed field by field only when that fails, to find the fields at fault.
"""

from __future__ import annotations

import codecs
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import repeat
from typing import Any, Union

import numpy as np
from numpy.typing import NDArray

from adr.files import decode, read_bytes

__all__ = [
    "CHOICE",
    "FINITE",
    "FLAG",
    "NUMBER_OR_NAN",
    "OPTIONAL",
    "TEXT",
    "WHOLE",
    "Column",
    "Columns",
    "FileProblem",
    "RowRule",
    "Schema",
    "Table",
    "read_table",
]

PathLike = Union[str, "os.PathLike[str]"]
Columns = dict[str, NDArray[Any]]

# Kinds of column: what a field may hold.
TEXT = "text"  # any text without a comma, not empty
CHOICE = "choice"  # one of Column.choices
WHOLE = "whole"  # decimal digits, in Column.lo..Column.hi
FLAG = "flag"  # 0 or 1
FINITE = "finite"  # a finite number
NUMBER_OR_NAN = "number_or_nan"  # a finite number, or nan for "no value"
OPTIONAL = "optional"  # a finite number, or empty for "none"

_NUMERIC = (WHOLE, FLAG, FINITE, NUMBER_OR_NAN, OPTIONAL)
_WHAT = {
    TEXT: "must not be empty",
    FLAG: "must be 0 or 1",
    WHOLE: "must be a whole number",
    FINITE: "must be a finite number",
    NUMBER_OR_NAN: "must be a finite number or nan",
    OPTIONAL: "must be a finite number or empty",
}
# Larger whole numbers do not survive the float the engine parses them into.
_MAX_WHOLE = 2**53


def _repr(v: Any) -> str:
    # repr gives the shortest text that reads back as the same double.
    return repr(float(v))


@dataclass(frozen=True)
class Column:
    """One column of a CSV file.

    Attributes:
        name: the header's name for it.
        kind: :data:`TEXT`, :data:`CHOICE`, :data:`WHOLE`, :data:`FLAG`, :data:`FINITE`,
            :data:`NUMBER_OR_NAN` or :data:`OPTIONAL`.
        unit: the unit of a number ("s", "stick units"), "" when it has none.
        doc: what it holds, in a phrase.
        choices: the allowed values of a :data:`CHOICE` column.
        lo, hi: the range of a :data:`WHOLE` column (``hi`` None: no upper bound).
        optional_in_header: files written before the column existed are still read; their
            rows hold NaN in it.
    """

    name: str
    kind: str
    unit: str = ""
    doc: str = ""
    choices: tuple[str, ...] = ()
    lo: int = 0
    hi: int | None = None
    optional_in_header: bool = False

    def __post_init__(self) -> None:
        if self.kind not in (TEXT, CHOICE, *_NUMERIC):
            raise ValueError(f"column {self.name}: unknown kind {self.kind!r}")
        if self.optional_in_header and self.kind not in (FINITE, NUMBER_OR_NAN, OPTIONAL):
            raise ValueError(f"column {self.name}: only a float column can be left out")

    def format(self, v: Any) -> str:
        """The field for value ``v`` as the writer writes it (``None`` for an empty
        :data:`OPTIONAL` field)."""
        if self.kind in (TEXT, CHOICE):
            return str(v)
        if self.kind == FLAG:
            return str(int(bool(v)))
        if self.kind == WHOLE:
            return str(int(v))
        if self.kind == OPTIONAL and v is None:
            return ""
        return _repr(v)

    @property
    def what(self) -> str:
        """What a field of this column must be, as the error messages say it."""
        if self.kind == CHOICE:
            return f"must be one of {', '.join(self.choices)}"
        return _WHAT[self.kind]


@dataclass(frozen=True)
class RowRule:
    """A rule across a row's columns.

    Attributes:
        broken: the rows (as a boolean array) of the columns that break the rule.
        message: what is wrong with row ``i`` of the columns, in a phrase.
    """

    broken: Callable[[Columns], NDArray[np.bool_]]
    message: Callable[[Columns, int], str]


@dataclass(frozen=True)
class Schema:
    """A CSV file's layout: its header is the columns' names in order.

    Attributes:
        file: the file's usual name (for documentation; messages name the real path).
        columns: the columns in order.
        rules: rules across a row's columns, checked on rows whose fields are all good.
        cut_off_hint: said after a cut-off last line is reported (what mends it).
    """

    file: str
    columns: tuple[Column, ...]
    rules: tuple[RowRule, ...] = ()
    cut_off_hint: str = ""
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_index", {c.name: i for i, c in enumerate(self.columns)})

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.columns)

    @property
    def header(self) -> str:
        """The header line, without its line ending."""
        return ",".join(self.names)

    def index(self, name: str) -> int:
        return self._index[name]

    def fields(self, values: Sequence[Any], start: int = 0) -> str:
        """``values`` of the columns from ``start`` on, formatted and joined by commas."""
        return ",".join(c.format(v) for c, v in zip(self.columns[start:], values))

    def line(self, values: Sequence[Any]) -> str:
        """A whole row with its line ending."""
        if len(values) != len(self.columns):
            raise ValueError(f"{self.file}: {len(values)} values for {len(self.columns)} columns")
        return self.fields(values) + "\n"


class FileProblem(ValueError):
    """A file of which no row can be read (empty, not text, a header without the columns).

    ``str()`` is the message to raise, naming the file; :attr:`detail` says the same for a
    report that names the file beside it.
    """

    def __init__(self, message: str, detail: str) -> None:
        super().__init__(message)
        self.detail = detail


@dataclass
class Table:
    """What :func:`read_table` read of a file.

    Attributes:
        path: the file.
        schema: its schema.
        columns: each schema column's values in the rows that passed (str, int64 or float64
            arrays; a column the header leaves out, see :attr:`Column.optional_in_header`,
            is NaN).
        lines: the 1-based line of each of those rows.
        problems: ``(line, what is wrong)`` of every row left out, in line order.
        cut_off: the line of a last line without a line ending (not read), or None.
        header: the header's names as found.
        absent: the leave-out-able columns the header leaves out.
    """

    path: str
    schema: Schema
    columns: Columns
    lines: NDArray[np.int64]
    problems: list[tuple[int, str]]
    cut_off: int | None
    header: tuple[str, ...]
    absent: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.lines)

    @property
    def exact(self) -> bool:
        """Whether the header is the schema's, column for column."""
        return self.header == self.schema.names

    def cut_off_message(self) -> str:
        """The message for a cut-off last line (see :attr:`cut_off`)."""
        return (
            f"{self.path}: line {self.cut_off}: the last line has no line ending; the file "
            f"looks truncated (was the program stopped while writing?){self.schema.cut_off_hint}"
        )

    def whole(self) -> Columns:
        """The columns, if the file is whole: its header is the schema's, every row passed
        and the last line is not cut off.

        Raises:
            ValueError: naming the file and the line of the first thing that is not so.
        """
        if not self.exact:
            raise ValueError(
                f"{self.path}: line 1: bad header {','.join(self.header)!r}; expected "
                f"{self.schema.header!r}"
            )
        if self.problems:
            line, what = self.problems[0]
            raise ValueError(f"{self.path}: line {line}: {what}")
        if self.cut_off is not None:
            raise ValueError(self.cut_off_message())
        return self.columns


def read_table(path: PathLike, schema: Schema, data: bytes | None = None) -> Table:
    """Read a CSV file against its schema (see the module's description).

    Args:
        path: the file (named in every message).
        schema: its columns.
        data: the file's bytes when they are already read (or only a part is to be read).

    Raises:
        FileProblem: the file is empty, its first line is cut off, or its header lacks a
            column that cannot be left out.
        OSError: the file cannot be read.
    """
    name = os.fspath(path)
    raw = read_bytes(name) if data is None else data
    if raw.startswith(codecs.BOM_UTF8):  # a spreadsheet program may save one
        raw = raw[len(codecs.BOM_UTF8) :]
    if not raw:
        what = f"empty (expected the header line {schema.header!r})"
        raise FileProblem(f"{name}: the file is {what}", what)
    try:
        text = decode(name, raw)
        bad_text: dict[int, str] = {}
    except ValueError:
        text, bad_text = _decode_lines(raw)
    lines = text.split("\n")
    cut_off = len(lines) if lines[-1] != "" else None
    lines.pop()
    if not lines:
        raise FileProblem(
            f"{name}: line 1: the only line has no line ending; the file looks truncated",
            "line 1 is cut off (no line ending); the file is not read",
        )
    if 1 in bad_text:
        raise FileProblem(f"{name}: line 1: {bad_text[1]}", f"line 1: {bad_text[1]}")
    header = tuple(c.strip() for c in lines[0].split(","))
    missing = [c.name for c in schema.columns if c.name not in header]
    lacking = [c for c in missing if not schema.columns[schema.index(c)].optional_in_header]
    if lacking:
        raise FileProblem(
            f"{name}: line 1: bad header {lines[0]!r}; expected {schema.header!r}",
            f"header lacks {', '.join(lacking)} (found {','.join(header)}); the file is not read",
        )
    # The data lines' text, without the final line ending (the fast split needs no join).
    body = text[len(lines[0]) + 1 : text.rfind("\n")]
    problems, good = _split_rows(lines, len(header), bad_text, body)
    columns, row_problems = _parse(schema, header, good)
    keep = np.ones(len(good), dtype=bool)
    for i, what in row_problems.items():
        problems[int(good.lines[i])] = what
        keep[i] = False
    return Table(
        path=name,
        schema=schema,
        columns={c: v[keep] for c, v in columns.items()},
        lines=good.lines[keep],
        problems=sorted(problems.items()),
        cut_off=cut_off,
        header=header,
        absent=tuple(missing),
    )


def _decode_lines(raw: bytes) -> tuple[str, dict[int, str]]:
    """Text of a file that is not all UTF-8, and what is wrong on each line that is not."""
    text = raw.decode("utf-8", errors="surrogateescape")
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    bad: dict[int, str] = {}
    for i, line in enumerate(text.split("\n")):
        at = next((j for j, ch in enumerate(line) if "\udc80" <= ch <= "\udcff"), None)
        if at is not None:
            byte = ord(line[at]) - 0xDC00
            bad[i + 1] = (
                f"not UTF-8 text (byte 0x{byte:02x} at column {at + 1}); the file is damaged "
                "or is not the file expected"
            )
    return text, bad


@dataclass
class _Rows:
    """The data lines that have the header's number of fields, split into fields."""

    lines: NDArray[np.int64]
    flat: list[str]  # row after row
    width: int

    def __len__(self) -> int:
        return len(self.lines)

    def column(self, j: int) -> list[str]:
        return self.flat[j :: self.width]


def _split_rows(
    lines: list[str], width: int, bad_text: Mapping[int, str], body: str
) -> tuple[dict[int, str], _Rows]:
    problems: dict[int, str] = {}
    commas = list(map(str.count, lines, repeat(",", len(lines))))
    if commas.count(width - 1) == len(lines) and not bad_text:
        # Every line has `width` fields, so one split of the body lays them out in rows.
        flat = body.replace("\n", ",").split(",") if len(lines) > 1 else []
        return problems, _Rows(np.arange(2, len(lines) + 1, dtype=np.int64), flat, width)
    kept: list[int] = []
    for i in range(1, len(lines)):
        if i + 1 in bad_text:
            problems[i + 1] = bad_text[i + 1]
        elif commas[i] != width - 1:
            problems[i + 1] = f"{commas[i] + 1} fields, expected {width} ({lines[0]})"
        else:
            kept.append(i)
    kept_lines = [lines[i] for i in kept]
    flat = ",".join(kept_lines).split(",") if kept_lines else []
    return problems, _Rows(np.array(kept, dtype=np.int64) + 1, flat, width)


def _parse(schema: Schema, header: tuple[str, ...], rows: _Rows) -> tuple[Columns, dict[int, str]]:
    """Every schema column of the rows, and the first problem of each row that has one."""
    n = len(rows)
    where = {c: j for j, c in enumerate(header)}
    present = [c for c in schema.columns if c.name in where]
    # The fields the checks read, taken before the engine's pass overwrites them.
    fields = {
        c.name: rows.column(where[c.name]) for c in present if c.kind not in (FINITE, NUMBER_OR_NAN)
    }
    numbers = _numbers_at_once(present, where, rows, fields)
    for c in present:
        if c.name not in fields:
            fields[c.name] = rows.column(where[c.name])
    columns: Columns = {}
    problems: dict[int, str] = {}
    for col in schema.columns:
        if col.name not in fields:  # left out of an older file's header
            columns[col.name] = np.full(n, np.nan)
            continue
        parsed = None if numbers is None else numbers.get(col.name)
        values, bad = _column(col, fields[col.name], parsed)
        columns[col.name] = values
        for i in np.flatnonzero(bad).tolist():
            if i not in problems:
                got = fields[col.name][i]
                problems[i] = f"column {col.name}: {_why(col, got)}, got {got!r}"
    ok = np.ones(n, dtype=bool)
    ok[list(problems)] = False
    for rule in schema.rules:
        if not n:
            break
        for i in np.flatnonzero(rule.broken(columns) & ok).tolist():
            problems[i] = rule.message(columns, i)
            ok[i] = False
    return columns, problems


def _numbers_at_once(
    present: list[Column], where: Mapping[str, int], rows: _Rows, fields: Mapping[str, list[str]]
) -> dict[str, NDArray[np.float64]] | None:
    """All numeric columns parsed by the engine in one pass over ``rows.flat`` (which it
    overwrites: the other columns' fields stand in as zeros), or None when any field is not
    a number (the columns are then parsed one by one)."""
    from adr import _core

    if not rows.flat:
        return None
    flat, width = rows.flat, rows.width
    numeric = [c for c in present if c.kind in _NUMERIC]
    numeric_at = {where[c.name] for c in numeric}
    for j in range(width):
        if j not in numeric_at:
            flat[j::width] = ["0"] * len(rows)
    for c in numeric:  # an empty optional field stands for NaN
        if c.kind == OPTIONAL:
            flat[where[c.name] :: width] = ["nan" if v == "" else v for v in fields[c.name]]
    values = _core.parse_csv_rows(",".join(flat).encode(), 0, len(flat))
    if values is None:
        return None
    table = values.reshape(len(rows), width)
    return {c.name: table[:, where[c.name]] for c in numeric}


def _text(col: Column, fields: list[str]) -> tuple[NDArray[np.str_], NDArray[np.bool_]]:
    """A text column (few distinct values, so built from their codes) and its bad fields."""
    distinct = sorted(set(fields))
    code = {v: i for i, v in enumerate(distinct)}
    codes = np.fromiter(map(code.__getitem__, fields), dtype=np.int64, count=len(fields))
    values = np.array(distinct, dtype=str)[codes]
    if col.kind == TEXT:
        wrong = [code[""]] if "" in code else []
    else:
        wrong = [code[v] for v in distinct if v not in col.choices]
    bad = np.isin(codes, wrong) if wrong else np.zeros(len(fields), dtype=bool)
    return values, bad


def _column(
    col: Column, fields: list[str], numbers: NDArray[np.float64] | None
) -> tuple[NDArray[Any], NDArray[np.bool_]]:
    """One column's values (placeholders where bad) and which of its fields are bad."""
    if col.kind in (TEXT, CHOICE):
        return _text(col, fields)
    if col.kind in (WHOLE, FLAG):
        return _whole(col, fields, numbers)
    x, unreadable = _floats(fields, numbers, empty_is_nan=col.kind == OPTIONAL)
    if col.kind == FINITE:
        bad = ~np.isfinite(x)
    elif col.kind == NUMBER_OR_NAN:
        bad = np.isinf(x) | unreadable
    else:  # OPTIONAL: NaN only from an empty field
        empty = np.array([v == "" for v in fields], dtype=bool)
        bad = (np.isnan(x) & ~empty) | np.isinf(x)
    x[bad] = np.nan
    return x, bad


def _float(v: str) -> float | None:
    """The number in a field, or None. ``float`` also takes digit separators ("1_000"),
    which no writer produces: a field like that is a typo, not a value."""
    if "_" in v:
        return None
    try:
        return float(v)
    except ValueError:
        return None


def _floats(
    fields: list[str], numbers: NDArray[np.float64] | None, *, empty_is_nan: bool
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The column as floats (NaN where a field is not a number, or is empty when
    ``empty_is_nan``), and which fields are not numbers."""
    from adr import _core

    all_read = np.zeros(len(fields), dtype=bool)
    if numbers is not None:
        return numbers.astype(np.float64, copy=True), all_read
    if not fields:
        return np.zeros(0), all_read
    text = [("nan" if v == "" else v) for v in fields] if empty_is_nan else fields
    at_once = _core.parse_csv_rows(",".join(text).encode(), 0, len(text))
    if at_once is not None:
        return at_once.reshape(-1).astype(np.float64), all_read
    out = np.empty(len(fields))
    unreadable = np.zeros(len(fields), dtype=bool)
    for i, v in enumerate(text):
        x = _float(v)
        out[i] = math.nan if x is None else x
        unreadable[i] = x is None
    return out, unreadable


def _whole(
    col: Column, fields: list[str], numbers: NDArray[np.float64] | None
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    n = len(fields)
    joined = "".join(fields)
    if numbers is not None and joined.isascii() and joined.isdigit():
        # Digits only, so each parsed float is its field's whole number (if not too large).
        values = numbers.copy()
        bad = (values >= _MAX_WHOLE) | (values < col.lo)
        if col.hi is not None:
            bad |= values > col.hi
        if col.kind == FLAG:
            bad |= values > 1
    else:
        values = np.zeros(n)
        bad = np.zeros(n, dtype=bool)
        for i, v in enumerate(fields):
            ok = v.isascii() and v.isdigit() and len(v) < 16
            x = int(v) if ok else -1
            if not ok or x < col.lo or (col.hi is not None and x > col.hi):
                bad[i] = True
            elif col.kind == FLAG and x > 1:
                bad[i] = True
            else:
                values[i] = x
    values[bad] = col.lo
    return values.astype(np.int64), bad


def _why(col: Column, field: str) -> str:
    """What is wrong with a bad field of ``col``."""
    if col.kind == WHOLE and col.hi is not None and field.isascii() and field.isdigit():
        return f"must be in {col.lo}..{col.hi}"
    return col.what
