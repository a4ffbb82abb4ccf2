"""rvq reproduce on tiny budgets: every section's summary line, on the terminal and in summary.txt."""

from __future__ import annotations

import dataclasses
import re

from rvq.cli.main import main
from rvq.experiments import reproduce
from rvq.report.document import summary_lines, to_html, to_markdown

TINY = dataclasses.replace(reproduce.QUICK, funcmax_seeds=3, navigation_seeds=2, navigation_episodes=20,
                           fig5_episodes=5, bar_seeds=2, bar_trials=4, bar_pretrain=3, bar_max_cycles=50,
                           bar_checkpoints=1, bar_eval_episodes=1, literal_bar_seeds=1, literal_bar_trials=2,
                           transfer_trials=2)


def test_summary_blocks_stay_off_the_page():
    blocks = [("h1", "title"), ("summary", "a line for the terminal"), ("p", "text")]
    assert summary_lines(blocks) == ["a line for the terminal"]
    assert "terminal" not in to_markdown(blocks) and "terminal" not in to_html(blocks, "t")


def test_reproduce_prints_each_sections_verdict_and_the_report(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(reproduce, "QUICK", TINY)
    out = tmp_path / "r"
    assert main(["reproduce", "--quick", "--no-progress", "--workers", "1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out.splitlines()
    lines = (out / "summary.txt").read_text().splitlines()
    assert printed == [*lines, f"report: {out / 'report.html'}  (and {out / 'report.md'})"]
    assert [line.split(":")[0] for line in lines] == ["function maximisation", *["navigation"] * 3, "bar", "bar x1.5"]
    # the verdict follows the numbers it quotes
    rates = [(float(a), float(b)) for a, b in re.findall(r"SRRV ([\d.]+) vs SRV ([\d.]+)", lines[0])]
    assert len(rates) == 2
    beats = all(a > b for a, b in rates)
    assert (", reproduced" in lines[0]) == beats and ("not reproduced" in lines[0]) == (not beats)
    for line in lines[1:4]:
        assert re.search(r": (reproduced|not reproduced) \(", line), line
    assert "fine-tuned, master frozen (2 trials)" in lines[5]
    assert (out / "report.html").is_file() and "Claim" in (out / "report.md").read_text()
