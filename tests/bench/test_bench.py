"""rvq bench: the rows it promises, with consistent counts (no timing is asserted)."""

import json

from rvq import compiled
from rvq.cli.main import main
from rvq.experiments import bench

TINY = bench.Budgets(user_steps=40, navigation_reference_episodes=1, navigation_fast_episodes=2,
                     bar_reference_trials=1, bar_fast_trials=1, fast_seeds_per_core=1, estimate_seeds_per_core=1,
                     vector_steps=2)


def engine_rows(agents, cores):
    """``(agent, engine, workers)`` of a task's rows up to its vector env ones."""
    rows = [("rvq", "user loop", 1)]
    for agent in agents:
        rows.append((agent, "reference", 1))
        if compiled.available():
            rows += [(agent, "fast", 1), (agent, "fast", cores)]
    return rows


def test_bar_rows_count_two_agent_steps_per_environment_step():
    result = bench.run(TINY, tasks=("bar",))
    rows = result["rows"]
    expected = engine_rows(bench.BAR_AGENTS, result["machine"]["cores"]) + [("random", "vector env", 1)]
    assert [(r["agent"], r["engine"], r["workers"]) for r in rows] == expected
    user = rows[0]
    assert user["steps"] == 2 * (TINY.user_steps // 2)
    assert user["vs_user_loop"] == 1.0
    for r in rows:
        assert r["task"] == "bar" and r["steps"] % 2 == 0 and r["steps"] > 0
        assert r["steps_per_second"] == r["steps"] / r["seconds"]
    assert rows[-1]["steps"] == TINY.vector_steps * bench.VECTOR_ENVS
    assert result["train_100_seeds"] == []  # the estimate is navigation's


def test_json_keys_are_the_documented_ones(capsys):
    assert main(["bench", "--json", "--quick", "--task", "bar"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) == {"machine", "rows", "train_100_seeds"}
    assert set(result["machine"]) == {"cores", "load_average", "python", "numpy", "numba"}
    for key in ("task", "agent", "engine", "workers", "steps", "seconds", "cpu_seconds", "steps_per_second",
                "steps_per_cpu_second", "vs_user_loop"):
        assert all(key in row for row in result["rows"]), key
    for key in bench.__doc__.split("``rows``")[1].split("``train_100_seeds``")[0].split("``")[1::2]:
        if key.isidentifier():
            assert all(key in row for row in result["rows"]), key


def test_json_prints_every_row_the_table_prints(capsys, monkeypatch):
    monkeypatch.setattr(bench, "QUICK", TINY)
    assert main(["bench", "--json", "--quick", "--task", "navigation"]) == 0
    result = json.loads(capsys.readouterr().out)
    expected = engine_rows(bench.NAVIGATION_AGENTS, result["machine"]["cores"]) + [
        ("random", "vector env", 1), ("rvq", "vector env + agent", 1)]
    assert [(r["agent"], r["engine"], r["workers"]) for r in result["rows"]] == expected
    table = bench.format_table(result).splitlines()
    assert len(table) == 2 + len(result["rows"]) + len(result["train_100_seeds"])
    assert [e["agent"] for e in result["train_100_seeds"]] == (["rvq", "srv", "q4", "q8"] if compiled.available() else [])
