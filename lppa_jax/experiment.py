"""The developmental loop driver (thesis §6.2–§6.4, §8.2): the public names of ``lppa_jax.driver``.

    result = run_experiment(ExperimentConfig(...), world)
    summary, arrays = summarize(result), run_arrays(result)

The driver is split by responsibility (see ``lppa_jax.driver``): ``config`` (configuration, schedule),
``worlds`` (world kinds, call and key numbering), ``state`` (types, set-up, the state constructor),
``step`` (the one loop step), ``boundary`` (test error, hand retraining), ``codec`` (checkpoints), ``run``
(the two drivers), ``build`` (a configuration and a world from the sweep's named options); summaries and
the runs.npz schema are ``lppa_jax.results.summary``.
"""
from lppa_jax.driver.boundary import hand_inputs, retrain_hand
from lppa_jax.driver.codec import config_digest, load_checkpoint, save_checkpoint, state_template
from lppa_jax.driver.config import HAND_MODELS, ExperimentConfig, Schedule, schedule
from lppa_jax.driver.run import run_experiment
from lppa_jax.driver.state import (ExperimentResult, ExperimentState, StepRecord, bootstrap_seed,
                                   initial_state, make_state, setup)
from lppa_jax.driver.worlds import WorldCalls, world_key
from lppa_jax.protocols import HostWorld, JaxWorld
from lppa_jax.results.summary import run_arrays, summarize

__all__ = [
    "ExperimentConfig", "HAND_MODELS", "Schedule", "schedule", "run_experiment",
    "ExperimentResult", "ExperimentState", "StepRecord", "bootstrap_seed", "initial_state", "make_state", "setup",
    "WorldCalls", "world_key", "HostWorld", "JaxWorld", "hand_inputs", "retrain_hand",
    "config_digest", "load_checkpoint", "save_checkpoint", "state_template", "run_arrays", "summarize",
]
