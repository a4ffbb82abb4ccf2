"""rvq reproduce on tiny budgets: every section's summary line, verdicts tied to their intervals,
labels in the figures' legends, a page that stands alone, and films of the trained agents."""

from __future__ import annotations

import contextlib
import dataclasses
import io
import re

import pytest

from rvq.cli.main import main
from rvq.experiments import reproduce
from rvq.report.claims import CLAIMS, NotJudged, claims_blocks
from rvq.report.document import summary_lines, to_html, to_markdown
from rvq.report.verdicts import TOO_FEW, judge
from tests import browser

TINY = dataclasses.replace(reproduce.QUICK, funcmax_seeds=3, navigation_seeds=2, navigation_episodes=20,
                           fig5_episodes=5, bar_seeds=2, bar_trials=4, bar_pretrain=3, bar_max_cycles=50,
                           bar_checkpoints=1, bar_eval_episodes=1, literal_bar_seeds=1, literal_bar_trials=2,
                           transfer_trials=2, variant_seeds=1, scaling_seeds=1, scaling_trials=2,
                           scaling_max_cycles=40)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """One tiny ``rvq reproduce --quick`` for every test here: its folder and what it printed."""
    out = tmp_path_factory.mktemp("reproduce") / "r"
    printed = io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(printed):
        mp.setattr(reproduce, "QUICK", TINY)
        assert main(["reproduce", "--quick", "--no-progress", "--workers", "1", "--out", str(out)]) == 0
    return out, printed.getvalue().splitlines()


def test_quick_leaves_the_variants_out_and_says_so(tmp_path):
    from rvq.experiments import variants

    assert reproduce.QUICK.variant_seeds == 0
    blocks = variants.section(tmp_path / "v", reproduce.QUICK, workers=1, engine="reference", progress=False)
    assert blocks[-1] == ("summary", "variants: not run (variant_seeds = 0; rvq reproduce without --quick runs them)")
    assert not (tmp_path / "v").exists()


def test_summary_blocks_stay_off_the_page():
    blocks = [("h1", "title"), ("summary", "a line for the terminal"), ("p", "text")]
    assert summary_lines(blocks) == ["a line for the terminal"]
    assert "terminal" not in to_markdown(blocks) and "terminal" not in to_html(blocks, "t")


def test_a_section_that_leaves_a_claim_out_is_refused():
    navigation = {c.key: ("measured", NotJudged("a reason")) for c in CLAIMS if c.section == "navigation"}
    assert len(claims_blocks("navigation", navigation)) == 1 + len(navigation)
    navigation.pop("fig4 shorter")
    with pytest.raises(ValueError, match="fig4 shorter"):
        claims_blocks("navigation", navigation)


VERDICT = r"(reproduced|not reproduced|inconclusive at this budget|too few seeds to judge)"
INTERVAL = r"P\(improvement\) ([\d.]+) \[([\d.]+), ([\d.]+)\]"
ESTIMATE = r"P\(improvement\) ([\d.]+) \(no interval under 5 seeds\)"


def test_reproduce_prints_each_sections_lines_and_the_report(tiny):
    out, printed = tiny
    lines = (out / "summary.txt").read_text().splitlines()
    assert printed == [*lines, f"report: {out / 'report.html'}  (and {out / 'report.md'}); a smoke budget: its "
                               "verdicts are indicative"]
    assert lines.pop(0) == reproduce.banner(TINY)
    # one line per claim, and after each robot section's claims a line of its own
    claimed = [c.section for c in CLAIMS]
    assert [line.split(":")[0] for line in lines] == [*claimed[:claimed.index("bar x1.5")], "bar",
                                                      *claimed[claimed.index("bar x1.5"):], "bar x1.5", "variants",
                                                      "scaling"]
    assert "fine-tuned, master frozen (2 trials)" in lines[-3]
    scaling = lines.pop()
    assert re.fullmatch(r"scaling: best greedy success by team size N=2 [\d.]+, N=3 [\d.]+", scaling), scaling
    assert (out / "scaling" / "n3-master-slave-rvq" / "agents" / "seed_000_robot_2.npz").is_file()
    md = (out / "report.md").read_text()
    for name in ("scaling_traces.png", "scaling_n2.gif", "scaling_n3.gif"):  # the traces, and a film per team size
        assert (out / "figures" / name).stat().st_size > 1000 and f"figures/{name}" in md, name
    assert re.search(r"N = 3: the rvq team of seed 0, greedy: (not )?through in \d+ steps", md)
    # --overwrite clears a folder of these names only: every one a reproduction writes must be among them
    assert {p.name for p in out.iterdir() if not p.name.startswith(".")} <= reproduce.REPRODUCTION_FILES
    assert re.fullmatch(r"variants: drawn gate, greedy success on held-out gates [\d.]+ \(plain\); moving goal, "
                        r"greedy success rvq [\d.]+; srv [\d.]+; q8 [\d.]+; other layouts, P\(rvq fewer steps\) "
                        r"against srv / q8: empty [\d.]+ / [\d.]+, cluttered [\d.]+ / [\d.]+", lines[-1]), lines[-1]
    assert (out / "report.html").is_file()


def test_every_claim_gets_the_verdict_its_interval_gives_or_a_reason(tiny):
    out, _ = tiny
    lines = (out / "summary.txt").read_text().splitlines()
    md = (out / "report.md").read_text()
    reasons = []
    for claim in CLAIMS:
        prefix = f"{claim.section}: {claim.text}: "
        line, = [line for line in lines if line.startswith(prefix)]
        said = line[len(prefix):]
        if said.startswith("not judged, because "):
            reasons.append(claim.key)
            assert len(said) > len("not judged, because ") + 10 and f"| {claim.text} | {claim.judged_on} |" in md
            continue
        verdict = re.match(VERDICT + r" \(", said).group(1)
        if verdict == TOO_FEW:  # under 5 seeds a side: the estimate, no interval and no verdict
            assert re.search(ESTIMATE, said) and not re.search(INTERVAL, said), line
            assert re.search(re.escape(f"| {claim.text} | {claim.judged_on} | ") + r"[^|]*" + ESTIMATE, md)
            continue
        (_, lo, hi), = re.findall(INTERVAL, said)
        assert verdict == judge(float(lo), float(hi)), line
        # the report's table row: the claim, what it is judged on, the measurement, the verdict
        assert re.search(re.escape(f"| {claim.text} | {claim.judged_on} | ") + r"[^|]*" + INTERVAL, md), claim.key
    # 4 trials per seed: the later windows of Fig. 7 are empty, and its step counts never carry over
    assert {"smoother", "fig7 level", "fig7 after 100", "fig7 after 450"} <= set(reasons)


def test_runs_carry_their_row_names_into_summaries_and_legends(tiny):
    out, _ = tiny
    import json

    assert json.loads((out / "navigation" / "rvq-paper" / "summary.json").read_text())["label"] == "rvq-paper"
    assert json.loads((out / "bar" / "rvq_master_first_frozen" / "summary.json").read_text())["label"] == \
        "rvq master first, frozen"
    md = (out / "report.md").read_text()
    for figure in ("fig4_paths.png", "fig6_traces.png", "fig7_steps.png", "nav_intervals.png", "bar_intervals.png",
                   "nav_rvq.gif", "bar_rvq.gif"):
        assert (out / "figures" / figure).stat().st_size > 0 and f"figures/{figure}" in md
    # the headline columns are the plain greedy policy's, the unstick aid beside them
    assert "| run | seeds | greedy success | with unstick (eval aid) |" in md


def test_the_page_stands_alone(tiny, tmp_path):
    out, _ = tiny
    page = (out / "report.html").read_text()
    sources = re.findall(r'<img src="([^"]+)"', page)
    assert len(sources) >= 10 and all(s.startswith(("data:image/png;base64,", "data:image/gif;base64,"))
                                      for s in sources)
    # moved away from its folder, it is still whole
    (tmp_path / "alone.html").write_text(page)
    assert "figures/" not in re.sub(r"<figcaption>.*?</figcaption>", "", page)


def test_watch_films_a_trained_run_and_names_what_mp4_needs(tiny, tmp_path, capsys, monkeypatch):
    from PIL import Image

    out, _ = tiny
    gif = tmp_path / "nav.gif"
    assert main(["watch", str(out / "navigation" / "rvq"), "--seed", "1", "--gif", str(gif)]) == 0
    said = capsys.readouterr().err
    frames = int(re.search(r"\((\d+) frames\)", said).group(1))
    with Image.open(gif) as image:
        assert image.size == (720, image.size[1]) and 1 <= image.n_frames <= frames
    assert main(["watch", str(out / "bar" / "rvq_master_first")]) == 0
    assert (out / "bar" / "rvq_master_first" / "watch_seed_0.gif").is_file()
    assert main(["watch", str(out / "navigation" / "rvq"), "--seed", "7"]) == 2
    assert "seed_007.npz" in capsys.readouterr().err
    from matplotlib import animation

    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    assert main(["watch", str(out / "navigation" / "rvq"), "--mp4", str(tmp_path / "x.mp4")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "ffmpeg" in err and not (tmp_path / "x.mp4").exists()


# --- the page in a real browser -------------------------------------------------------------

CHECK_SCRIPT = """<script>
window.__rvqErrors = [];
window.addEventListener('error', e => window.__rvqErrors.push(
  e.message || ('failed to load ' + (e.target && e.target.tagName))), true);
const __rvqConsoleError = console.error;
console.error = (...args) => { window.__rvqErrors.push(args.join(' ')); __rvqConsoleError.apply(console, args); };
window.addEventListener('load', () => {
  const images = Array.from(document.images).map(i => ({alt: i.alt.slice(0, 80), complete: i.complete,
                                                         width: i.naturalWidth}));
  const pre = document.createElement('pre');
  pre.id = 'rvq-check';
  pre.textContent = JSON.stringify({images: images, errors: window.__rvqErrors});
  document.body.appendChild(pre);
});
</script>"""


def _chromium() -> str:
    return browser.chromium("the report's browser check")


def browser_check(chromium: str, page, tmp_path) -> dict:
    """Load ``page`` in headless Chromium: each image's load state and width, the page's errors, its console."""
    import html
    import json

    checked = tmp_path / f"checked-{page.name}"
    text = page.read_text()
    checked.write_text(text.replace("<head>", "<head>" + CHECK_SCRIPT, 1))
    dom, console, run = browser.load(chromium, checked.as_uri(), tmp_path / f"profile-{page.stem}")
    found = re.search(r'<pre id="rvq-check">(.*?)</pre>', dom, re.S)
    assert found, f"chromium printed no check result (exit {run.returncode}): {run.stderr[-2000:]}"
    result = json.loads(html.unescape(found.group(1)))
    # the page's console, as Chromium logs it; the check script itself writes nothing there
    result["console"] = console
    return result


def test_the_report_renders_in_a_browser_with_every_image(tiny, tmp_path):
    chromium = _chromium()
    out, _ = tiny
    moved = tmp_path / "report.html"  # alone, away from its figures
    moved.write_text((out / "report.html").read_text())
    result = browser_check(chromium, moved, tmp_path)
    expected = len(re.findall(r"<img ", moved.read_text()))
    assert expected >= 10 and len(result["images"]) == expected
    broken = [i["alt"] for i in result["images"] if not (i["complete"] and i["width"] > 0)]
    assert broken == []
    assert result["errors"] == [] and result["console"] == []


def test_the_browser_check_sees_a_broken_image_and_a_console_error(tmp_path):
    chromium = _chromium()
    page = tmp_path / "bad.html"
    page.write_text("<!doctype html><html><head><meta charset='utf-8'></head><body>"
                    "<img alt='gone' src='data:image/png;base64,bm90IGEgcG5n'>"
                    "<script>console.error('rvq-test-error')</script></body></html>")
    result = browser_check(chromium, page, tmp_path)
    assert [(i["alt"], i["width"]) for i in result["images"]] == [("gone", 0)]
    assert "rvq-test-error" in result["errors"]
    assert any("rvq-test-error" in line for line in result["console"])


def test_a_quick_report_says_it_is_a_smoke_run_on_the_page_and_the_terminal(tiny):
    out, printed = tiny
    banner = reproduce.banner(TINY)
    assert banner.startswith("smoke budget: 2 seeds x 20 episodes; verdicts are indicative (the bar: 2 seeds x 4 "
                             "trials; without --quick, 20 x 1000 and 20 x 600)")
    assert printed[0] == banner and printed[-1].endswith("a smoke budget: its verdicts are indicative")
    md = (out / "report.md").read_text()
    assert md.splitlines()[2] == f"> **{banner}**"
    page = (out / "report.html").read_text()
    shown = re.search(r'<div class="banner">(.*?)</div>', page).group(1)
    assert shown == banner.replace("'", "&#x27;") and page.index(shown) < page.index("<h2>")
    # the budgets are a table beside the full run's, not a blob of JSON
    assert "| budget | this run | rvq reproduce (the full run) |" in md
    assert "| `navigation_seeds` | 2 | 20 |" in md and "| `bar_trials` | 4 | 600 |" in md
    assert '{"funcmax_seeds"' not in md and "smoke" not in md.split("| budget |")[1].split("\n\n")[0]


def test_a_full_report_has_no_banner():
    blocks = reproduce.head(reproduce.ReproduceConfig())
    assert [b[0] for b in blocks] == ["h1", "p", "table"]
    assert not any("smoke" in str(b) for b in blocks)


PAIR = r"\[-?\d+\.\d+, -?\d+\.\d+\]"  # as the tables print an interval: [1.15, 1.21] (a field's range is integers)


def test_no_interval_is_printed_under_five_seeds(tiny):
    out, _ = tiny
    # every run of the tiny reproduction has at most 3 seeds
    for text in ((out / "report.md").read_text(), (out / "summary.txt").read_text()):
        body = re.sub(r"!\[[^]]*\]\([^)]*\)", "", text)  # image captions name no intervals either
        assert re.findall(PAIR, body) == []
        assert "no interval under 5 seeds" in body


def test_the_fig4_row_says_the_step_lengths_differ(tiny):
    out, _ = tiny
    row, = [line for line in (out / "report.md").read_text().splitlines() if line.startswith("| Fig. 4:")]
    assert "The step lengths differ: the paper's 126 and 105 are steps of its robot" in row
    assert "the shortest path, 774 field units, takes 39 of them" in row


TRACKER = re.compile(r"\b(issues?|sessions?|branch(es)?|engineers?|helpers?|tracker|ticket)\b|#\d+\b", re.I)


def test_the_report_names_no_tracker(tiny):
    out, printed = tiny
    for text in ((out / "report.md").read_text(), "\n".join(printed)):
        assert TRACKER.findall(re.sub(r"\(data:[^)]*\)", "", text)) == []


def test_a_replay_ends_where_its_watch_says(tiny):
    from rvq.experiments.bar import greedy_team_trace
    from rvq.experiments.navigation import greedy_trace

    out, _ = tiny
    seen = []

    def third_step(obs):  # the reset's observation, then one per step
        seen.append(obs)
        return len(seen) > 3

    trace, success, steps, _ = greedy_trace(out / "navigation" / "rvq", 0, until=third_step)
    assert (steps, success, len(trace)) == (3, False, 4)  # the shortest path takes 39
    assert [len(o) for o in seen] == [2] * 4
    seen.clear()
    trace, stats, _ = greedy_team_trace(out / "bar" / "rvq_master_first", 0, until=third_step)
    assert (stats.steps, stats.success, len(trace)) == (3, False, 4)
    assert len({len(o) for o in seen}) == 1 and len(seen[0]) > 2  # both robots' observations, one after the other
