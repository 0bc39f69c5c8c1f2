"""The thesis's qualitative claims on the toy world, set up honestly (defaults, no tuning)."""
import dataclasses

import numpy as np
import pytest

from lppa_jax import experiment as ex
from lppa_jax.worlds import toy
from lppa_jax.learner import LearnerConfig
from lppa_jax.learner.readings import LATENT_UNIFORM
from lppa_jax.worlds.robot.task import REACH

# Hand models off: they never feed back into the learner (own key, own state), and the claims here are the
# learner's; the default hand models would only add training time.
CFG = ex.ExperimentConfig(n_seeds=3, strategies=("lppa", "random"), n_interactions=1500, n_bootstrap=500,
                          n_test=500, chunk=100, hand=None,
                          learner=LearnerConfig(max_regions=32, capacity=1024, gamma_len=64, sample_attempts=256,
                                                world=REACH))


@pytest.fixture(scope="module")
def summary():
    return ex.summarize(ex.run_experiment(CFG, ex.JaxWorld(toy.execute)))


def test_lppa_test_error_below_random(summary):
    lppa = np.asarray(summary["strategies"]["lppa"]["test_error"]["mean"])
    rand = np.asarray(summary["strategies"]["random"]["test_error"]["mean"])
    assert lppa[-1] < rand[-1]


@pytest.mark.xfail(strict=True, reason="finding: with §6.4's split count the two initial regions split only after "
                   "≈ 340–450 loop samples; until then each region's box-sampled data mixes in the other family's "
                   "outcomes and the test error rises (1.33 at t = 500 → 1.40 at t = 1000, 1.35 at t = 1500)")
def test_lppa_test_error_falls(summary):
    lppa = np.asarray(summary["strategies"]["lppa"]["test_error"]["mean"])
    assert lppa[-1] < lppa[0]


def _grasp_first(summary) -> bool:
    """LPPA draws more of its first 300 loop steps from grasp regions than random region choice does."""
    share = np.asarray(summary["strategies"]["lppa"]["family_share"]["grasp"])
    rand = np.asarray(summary["strategies"]["random"]["family_share"]["grasp"])
    return share[:3].mean() > rand[:3].mean()


@pytest.mark.xfail(strict=True, reason="finding, under the default reading (actions drawn uniformly and kept where "
                   "their latent image falls in the box): the grasp region, predicted well from the start, has LP "
                   "that is noise and freezes negative between ε-visits, and push regions win; the 10-seed toy "
                   "multiverse gives grasp share early 0.52 (docs/results/multiverse/table.md). Under latent-uniform "
                   "sampling it comes out: next test")
def test_lppa_concentrates_on_learnable_family_first(summary):
    assert _grasp_first(summary)


@pytest.fixture(scope="module")
def latent_uniform():
    """The same runs under the reading ``sampling=1`` (an action drawn for a uniform point of the box's latent
    square; docs/design/learner.md, "Open readings"): the same program, another traced value."""
    cfg = dataclasses.replace(CFG, params=dataclasses.replace(CFG.params, sampling=LATENT_UNIFORM),
                              n_interactions=800)        # the claim is about the first 300 loop steps
    return ex.summarize(ex.run_experiment(cfg, ex.JaxWorld(toy.execute)))


def test_lppa_concentrates_on_learnable_family_first_under_latent_uniform_sampling(latent_uniform):
    """Under this reading LPPA draws 0.80 of its early loop steps from grasp regions on the toy world, against
    random region choice's ≈ 0.5 (10-seed toy multiverse, control check b reproduced there; why:
    docs/results/multiverse/README.md)."""
    assert _grasp_first(latent_uniform)
