"""The LPPA learner (thesis §6.2–§6.4) in ask/tell form: ``ask_tell`` (``ask``, ``tell`` and their batched
forms), ``config`` (``LearnerConfig``, ``LearnerParams``), ``state`` (``Memory``, ``LearnerState``, ``init``),
``models`` (each region's forward model, γ history and learning progress), ``strategies`` (LPPA, random,
variance: three values of ``lppa_jax.strategy.Strategy``, the interface at the bottom of the house),
``readings`` (the open readings' values)."""
from lppa_jax.learner.ask_tell import ask, ask_runs, best_split, current_leaf, record, split_due, tell, tell_runs
from lppa_jax.learner.config import LearnerConfig, LearnerParams
from lppa_jax.learner.models import (family_lp, gamma_histories, gamma_value, predict, region_data, region_interest,
                                     region_lp, region_model, region_weights, units)
from lppa_jax.learner.readings import TRACED_READINGS
from lppa_jax.learner.state import LearnerState, Memory, init
from lppa_jax.strategy import Strategy
from lppa_jax.regions import LatentMap

__all__ = ["LearnerConfig", "LearnerParams", "LearnerState", "Memory", "Strategy", "init", "ask", "ask_runs", "tell",
           "tell_runs", "current_leaf", "region_lp", "family_lp", "gamma_histories", "predict"]
