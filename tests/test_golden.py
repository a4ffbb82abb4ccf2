"""The default paper runs give the results pinned in tests/golden_records.json, bit for bit.

This is what "the default runs are unchanged" rests on. A failure means a change altered a
default result: if that was the intent, rewrite the record (``python tests/golden_runs.py``)
and say why in the commit; if not, the change has a bug.
"""

import json

import pytest

from golden_runs import RECORDS, TASKS, fingerprints


@pytest.mark.parametrize("task", TASKS)
def test_default_run_matches_its_record(task):
    record = json.loads(RECORDS.read_text())[task]
    got = fingerprints(task)
    changed = sorted(k for k in record["sha256"] if got.get(k) != record["sha256"][k])
    assert set(got) == set(record["sha256"]) and not changed, (
        f"`{record['command']}` no longer gives its recorded results ({', '.join(changed) or 'other files'}): "
        "rewrite tests/golden_records.json with `python tests/golden_runs.py` only for a change meant to alter "
        "the default results, and say why in the commit")
