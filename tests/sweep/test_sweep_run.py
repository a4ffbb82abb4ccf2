import json

import pytest

import sweep_toyjobs
from rvq.errors import ConfigError
from rvq.sweep import load_results, run_sweep


def folder_bytes(root):
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file() and p.name != ".sweep.lock"}


def test_serial_and_process_backends_write_identical_files(tmp_path, make_spec):
    spec = make_spec(tmp_path)
    serial = run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "serial", backend="serial", progress=False)
    process = run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "process", backend="process", workers=2, progress=False)
    assert serial.ok and process.ok and serial.ran == process.ran == 12
    assert folder_bytes(tmp_path / "serial") == folder_bytes(tmp_path / "process")
    assert len(list((tmp_path / "serial" / "jobs").glob("*.json"))) == 12


def test_records_carry_the_job_and_its_result(tmp_path, make_spec):
    spec = make_spec(tmp_path, seeds=2)
    run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "out", backend="serial", progress=False)
    records = load_results(tmp_path / "out")
    assert [(r["params"]["a"], r["params"]["b"], r["seed_index"]) for r in records] == [
        (a, b, i) for a in (1, 2) for b in (10, 20) for i in (0, 1)
    ]
    first = records[0]
    assert first["status"] == "ok" and first["error"] is None
    assert first["result"]["seed"] == first["seed"] == spec.jobs()[0].seed
    assert json.loads((tmp_path / "out" / "sweep.json").read_text())["configurations"] == list(spec.configurations)


def test_a_second_run_runs_nothing(tmp_path, make_spec):
    spec = make_spec(tmp_path, seeds=2)
    run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "out", backend="serial", progress=False)
    again = run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "out", backend="process", progress=False)
    assert (again.skipped, again.ran) == (8, 0)
    assert set(sweep_toyjobs.completions(tmp_path).values()) == {1}


@pytest.mark.parametrize("backend", ["serial", "process"])
def test_a_raising_job_is_recorded_the_others_finish_and_a_rerun_retries_it(tmp_path, make_spec, backend):
    curse = tmp_path / "curse"
    curse.touch()
    spec = make_spec(tmp_path, seeds=2, curse_file=str(curse))
    outcome = run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "out", backend=backend, workers=2, progress=False)
    assert (outcome.ran, outcome.failed) == (8, 4)  # a = 2 is cursed: 2 values of b x 2 seeds
    failures = [r for r in load_results(tmp_path / "out") if r["status"] == "error"]
    assert {r["id"] for r in failures} == set(outcome.failed_ids)
    assert all(r["params"]["a"] == 2 for r in failures)
    assert failures[0]["error"] == "ValueError: a = 2 is cursed"
    assert "second line of the message" in failures[0]["traceback"]
    assert "toy_job" in failures[0]["traceback"]

    curse.unlink()
    retry = run_sweep(spec, sweep_toyjobs.toy_job, tmp_path / "out", backend=backend, workers=2, progress=False)
    assert (retry.skipped, retry.ran, retry.failed) == (4, 4, 0)
    assert set(sweep_toyjobs.completions(tmp_path).values()) == {1}


def test_a_different_spec_in_the_same_folder_is_refused_and_nothing_is_overwritten(tmp_path, make_spec):
    run_sweep(make_spec(tmp_path, seeds=2), sweep_toyjobs.toy_job, tmp_path / "out", backend="serial", progress=False)
    before = folder_bytes(tmp_path / "out")
    with pytest.raises(ConfigError, match=r"holds a different sweep \(seeds: 2 there, 3 now\)"):
        run_sweep(make_spec(tmp_path, seeds=3), sweep_toyjobs.toy_job, tmp_path / "out", backend="serial", progress=False)
    with pytest.raises(ConfigError, match="holds a different sweep"):
        run_sweep(make_spec(tmp_path, seeds=2, sleep=0), sweep_toyjobs.toy_job, tmp_path / "out", backend="serial", progress=False)
    assert folder_bytes(tmp_path / "out") == before


def test_a_folder_holding_something_else_is_refused(tmp_path, make_spec):
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not empty and holds no sweep.json"):
        run_sweep(make_spec(tmp_path), sweep_toyjobs.toy_job, other, backend="serial", progress=False)
    assert [p.name for p in other.iterdir()] == ["notes.txt"]


def test_no_temporary_files_are_left(tmp_path, make_spec):
    out = tmp_path / "out"
    run_sweep(make_spec(tmp_path, seeds=2), sweep_toyjobs.toy_job, out, backend="serial", progress=False)
    leftovers = [p.name for p in out.rglob("*") if p.name.startswith(".tmp")]
    assert leftovers == []


def test_stale_temporary_files_of_a_killed_run_are_cleared(tmp_path, make_spec):
    out = tmp_path / "out"
    spec = make_spec(tmp_path, seeds=1)
    run_sweep(spec, sweep_toyjobs.toy_job, out, backend="serial", progress=False)
    (out / "jobs" / ".tmp-half-written.json").write_text('{"id": ')
    run_sweep(spec, sweep_toyjobs.toy_job, out, backend="serial", progress=False)
    assert not list(out.rglob(".tmp*"))


@pytest.mark.parametrize(
    "job_fn, message",
    [
        (sweep_toyjobs.non_dict_job, "TypeError: job_fn must return a dict, got list"),
        (sweep_toyjobs.unjsonable_job, "TypeError: job result holds a object, which is not JSON data"),
    ],
)
def test_results_that_are_not_json_tables_are_job_errors(tmp_path, make_spec, job_fn, message):
    outcome = run_sweep(make_spec(tmp_path, seeds=1), job_fn, tmp_path / "out", backend="serial", progress=False)
    assert outcome.failed == 4
    assert {r["error"] for r in load_results(tmp_path / "out")} == {message}


def test_numpy_values_in_results_become_json_numbers(tmp_path, make_spec):
    run_sweep(make_spec(tmp_path, seeds=1), sweep_toyjobs.numpy_job, tmp_path / "out", backend="serial", progress=False)
    result = load_results(tmp_path / "out")[0]["result"]
    assert result == {"f32": 0.5, "i64": 7, "vector": [0, 1, 2], "flag": True}


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"backend": "threads"}, "unknown backend 'threads'"),
        ({"backend": "serial", "address": "auto"}, "address is only used by the ray backend"),
        ({"backend": "process", "workers": 0}, "workers must be a positive integer"),
    ],
)
def test_bad_run_options_are_config_errors_before_anything_is_written(tmp_path, make_spec, kwargs, message):
    with pytest.raises(ConfigError, match=message):
        run_sweep(make_spec(tmp_path), sweep_toyjobs.toy_job, tmp_path / "out", progress=False, **kwargs)
    assert not (tmp_path / "out").exists()


def test_missing_ray_is_a_config_error_naming_the_extra(tmp_path, make_spec, monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "ray", None)  # makes `import ray` fail
    with pytest.raises(ConfigError, match=r"ray backend needs ray: pip install -e '\.\[ray\]' from a checkout"):
        run_sweep(make_spec(tmp_path), sweep_toyjobs.toy_job, tmp_path / "out", backend="ray", progress=False)
    assert not (tmp_path / "out").exists()


def test_progress_goes_to_stderr(tmp_path, make_spec, capsys):
    run_sweep(make_spec(tmp_path, seeds=1), sweep_toyjobs.toy_job, tmp_path / "out", backend="serial")
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "4/4" in captured.err
    assert "sweep: 4 jobs, 0 done before, 4 ran now" in captured.err


def test_a_job_function_workers_cannot_import_is_refused_clearly(tmp_path, make_spec):
    with pytest.raises(TypeError, match="job_fn must be a top-level function"):
        run_sweep(make_spec(tmp_path), lambda params, seed: {}, tmp_path / "out", backend="process", progress=False)
