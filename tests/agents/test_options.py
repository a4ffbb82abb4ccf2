"""A config names an option by word and a step reads it as a number: the two must name the same option.

The words are the config fields' Literals, the numbers the constants that rvq.units' rules compare
with, declared beside their Literal there and gathered in rvq.units.learner.OPTION_CODES. Reordering a
Literal, or adding a word, must not swap or lose what a step does.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Literal

import gymnasium as gym
import pytest

import rvq  # noqa: F401  (registers the environments)
from rvq.agents import AGENT_KINDS, make_agent
from rvq.agents.steps import CONSTRUCTION_FIELDS, step_params
from rvq.units import learner, qlearning, reinforcement, srv
from rvq.units.learner import OPTION_CODES


def literal_fields(config_class):
    hints = typing.get_type_hints(config_class)
    return {f.name: hints[f.name] for f in dataclasses.fields(config_class)
            if typing.get_origin(hints[f.name]) is Literal and f.name not in CONSTRUCTION_FIELDS}


def test_every_literal_step_field_has_one_distinct_code_per_word():
    seen = set()
    for cls in AGENT_KINDS.values():
        for name, hint in literal_fields(cls.config_class).items():
            seen.add(name)
            codes = OPTION_CODES[name]
            assert set(codes) == set(typing.get_args(hint)), name
            assert sorted(codes.values()) == list(range(len(codes))), name
    assert seen == set(OPTION_CODES)


def test_the_configs_take_their_literals_from_the_rules_modules():
    # declared once, beside the numbers: the config's type is the very alias the rules' module holds
    hints = {**typing.get_type_hints(AGENT_KINDS["rvq"].config_class), **typing.get_type_hints(AGENT_KINDS["srv"].config_class)}
    assert hints["exploration"] is qlearning.Exploration and hints["target"] is qlearning.Target
    assert hints["q_features"] is qlearning.QFeatures and hints["q_step"] is qlearning.QStep
    assert hints["stuck_target"] is qlearning.StuckTarget and hints["q_update"] is learner.QUpdate
    assert hints["critic"] is srv.Critic and hints["reinforcement"] is reinforcement.Reinforcement


@pytest.mark.parametrize("kind", sorted(AGENT_KINDS))
def test_each_word_reaches_the_step_as_its_number(kind):
    env = gym.make("rvq/Navigation-v0")
    config_class = AGENT_KINDS[kind].config_class
    for name in literal_fields(config_class):
        for word, code in OPTION_CODES[name].items():
            agent = make_agent(kind, env.observation_space, env.action_space, config_class(**{name: word}))
            assert getattr(step_params(agent), name) == code, (kind, name, word)
