"""Function maximisation (Section III): the maximiser, the searchers, the config, the target."""

import math

import numpy as np
import pytest

from rvq.config import from_mapping
from rvq.errors import ConfigError
from rvq.experiments import funcmax
from rvq.experiments.funcmax import FuncMaxConfig, global_maximiser, objective
from rvq.runs.seeding import run_generator


@pytest.mark.parametrize("eta", [0.2, 0.1, 0.05])
def test_global_maximiser_is_a_true_maximum(eta):
    x_star, y_star = global_maximiser(eta, 0.1, 1.0)
    assert 0.1 < x_star < 1.0
    assert y_star == pytest.approx(objective(x_star, eta), abs=0)
    xs = np.linspace(0.1, 1.0, 1_000_001)
    ys = xs * np.sin(1.0 / (eta * xs))
    assert ys.max() <= y_star + 1e-12  # no point of a 10^6 grid beats it
    # y'(x) = sin(1 / (eta x)) - cos(1 / (eta x)) / (eta x) vanishes at an interior maximum
    u = 1.0 / (eta * x_star)
    assert abs(math.sin(u) - u * math.cos(u)) < 1e-6
    # and it is a maximum, not a minimum: nearby points are lower
    assert objective(x_star - 1e-4, eta) < y_star and objective(x_star + 1e-4, eta) < y_star


def test_known_maximiser_for_eta_02():
    # y = x sin(5 / x): the top peak solves tan(5/x) = 5/x on the branch 5/x in (2 pi, 5 pi / 2)
    x_star, y_star = global_maximiser(0.2, 0.1, 1.0)
    u = 5.0 / x_star
    assert 2 * math.pi < u < 2.5 * math.pi
    assert x_star == pytest.approx(0.6472281, abs=1e-6)


@pytest.mark.parametrize("agent", sorted(funcmax.SEARCHERS))
def test_searchers_are_deterministic_per_seed(agent):
    cfg = FuncMaxConfig(agent=agent, evals=200, seeds=1)
    search = funcmax.SEARCHERS[agent]
    a = search(cfg, run_generator(0, 3))
    b = search(cfg, run_generator(0, 3))
    c = search(cfg, run_generator(0, 4))
    assert a.shape == (200,)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.all((a >= cfg.low) & (a <= cfg.high))


def test_run_is_reproducible_and_seeds_are_independent_of_count():
    small = funcmax.run(FuncMaxConfig(evals=100, seeds=3))
    large = funcmax.run(FuncMaxConfig(evals=100, seeds=5))
    np.testing.assert_array_equal(small.means, large.means[:3])
    np.testing.assert_array_equal(small.means, funcmax.run(FuncMaxConfig(evals=100, seeds=3)).means)


def test_srrv_mean_is_the_best_point_tried():
    # the SRRV unit records the best trial, so the objective at its mean never decreases
    cfg = FuncMaxConfig(evals=300, seeds=1)
    means = funcmax.search_srrv(cfg, run_generator(0, 0))
    values = np.array([objective(x, cfg.eta) for x in means])
    assert np.all(np.diff(values) >= 0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"eta": 0.0}, "eta"),
        ({"eta": -0.2}, "eta"),
        ({"eta": math.nan}, "eta"),
        ({"low": 0.5, "high": 0.5}, "low"),
        ({"low": 0.8, "high": 0.5}, "low"),
        ({"low": 0.0}, "low"),
        ({"low": -1.0}, "low"),
        ({"high": math.inf}, "high"),
        ({"evals": 0}, "evals"),
        ({"seeds": 0}, "seeds"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"srrv_alpha": -1.0}, "srrv_alpha"),
        ({"srv_sigma_min": 2.0}, "srv_sigma_min"),
        ({"srv_sigma_min": 0.0}, r"srv_sigma_min must lie in \(0, 1\]"),  # eq. (7) divides by sigma
    ],
)
def test_bad_config_names_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        FuncMaxConfig(**kwargs)
    with pytest.raises(ConfigError, match=field):
        from_mapping(FuncMaxConfig, kwargs)


@pytest.mark.parametrize("data, field", [({"agent": "nope"}, "agent"), ({"evals": "abc"}, "evals"),
                                         ({"eta": True}, "eta"), ({"nope": 1}, "nope")])
def test_bad_user_input_names_the_field(data, field):
    with pytest.raises(ConfigError, match=field):
        from_mapping(FuncMaxConfig, data)


@pytest.mark.parametrize("eta", [0.2, 0.1])
def test_srrv_reaches_the_target(eta):
    srrv = funcmax.run(FuncMaxConfig(agent="srrv", eta=eta, evals=500, seeds=100))
    rand = funcmax.run(FuncMaxConfig(agent="random", eta=eta, evals=500, seeds=100))
    s, r = srrv.summary(), rand.summary()
    assert s["successes"] >= 95, s
    assert s["success_rate"] > r["success_rate"], (s["success_rate"], r["success_rate"])
    assert s["maximiser"] == pytest.approx(global_maximiser(eta, 0.1, 1.0)[0])
    # success means the final mean is within the tolerance of the maximiser
    final_errors = np.abs(srrv.means[:, -1] - srrv.maximiser)
    assert (final_errors <= 1e-3).sum() == s["successes"]
