"""Counterbalancing: the sessions of a study folder alternate the order of ADR and ADR_s."""

import json

import pytest

from adr.task import Session, SessionMismatch, TaskOptions
from adr.task.targets import CONDITION_ORDERS, condition_order

ADR_FIRST, ADR_S_FIRST = CONDITION_ORDERS


def _open(folder, participant, **kw):
    with Session(folder, TaskOptions(participant, **kw)):
        pass
    return json.loads((folder / "session.json").read_text())


@pytest.mark.parametrize("n", [1, 2, 5, 6, 7])
def test_sessions_of_a_study_folder_alternate_the_order(tmp_path, n):
    # IDs without numbers, the case that used to give everyone ADR first.
    names = ["alice", "bob", "carol", "dave", "eve", "frank", "grace"][:n]
    orders = [tuple(_open(tmp_path / name, name)["order"]) for name in names]
    assert orders == [CONDITION_ORDERS[i % 2] for i in range(n)]
    assert abs(orders.count(ADR_FIRST) - orders.count(ADR_S_FIRST)) == n % 2


def test_session_json_records_the_rule(tmp_path):
    _open(tmp_path / "a", "a")
    rec = _open(tmp_path / "b", "b")
    assert rec["order"] == list(ADR_S_FIRST)
    assert "1 started with ADR and 0 with ADR_s" in rec["order_rule"]


def test_order_option_overrides_and_counts_for_the_next(tmp_path):
    rec = _open(tmp_path / "a", "a", order=ADR_S_FIRST)
    assert rec["order"] == list(ADR_S_FIRST) and rec["order_rule"] == "given (--order)"
    assert _open(tmp_path / "b", "b")["order"] == list(ADR_FIRST)


def test_a_resume_keeps_its_order_whatever_was_added_since(tmp_path):
    first = _open(tmp_path / "a", "a")["order"]
    _open(tmp_path / "b", "b")
    _open(tmp_path / "c", "c")
    assert _open(tmp_path / "a", "a")["order"] == first
    assert _open(tmp_path / "a", "a", order=tuple(first))["order"] == first
    with pytest.raises(SessionMismatch, match="--order"):
        _open(tmp_path / "a", "a", order=tuple(reversed(first)))


def test_damaged_or_foreign_sibling_folders_do_not_count(tmp_path):
    (tmp_path / "notes").mkdir()
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "session.json").write_text("{cut off")
    assert condition_order(tmp_path / "new")[0] == ADR_FIRST


def test_an_explicit_order_is_checked():
    with pytest.raises(ValueError, match="ADR,ADR_s or ADR_s,ADR"):
        condition_order("x", ["ADR", "ADR"])
