"""The thesis's qualitative claims on the toy world, set up honestly (defaults, no tuning)."""
import numpy as np
import pytest

from lppa_jax import experiment as ex, toy_world
from lppa_jax.learner import LearnerConfig

# Hand models off: they never feed back into the learner (own key, own state), and the claims here are the
# learner's; the default hand models would only add training time.
CFG = ex.ExperimentConfig(n_seeds=3, strategies=("lppa", "random"), n_interactions=1500, n_bootstrap=500,
                          n_test=500, chunk=100, hand=None,
                          learner=LearnerConfig(max_regions=32, capacity=1024, gamma_len=64, sample_attempts=256))


@pytest.fixture(scope="module")
def summary():
    return ex.summarize(ex.run_experiment(CFG, ex.JaxWorld(toy_world.execute)))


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


@pytest.mark.xfail(strict=True, reason="finding: with eq. 6.1 + argmax, the grasp region, predicted well from the "
                   "start (γ ≈ 0.85 under the object-size rule), has LP that is noise, freezes negative between "
                   "ε-visits, and push regions (γ ≈ 0.1) win")
def test_lppa_concentrates_on_learnable_family_first(summary):
    share = np.asarray(summary["strategies"]["lppa"]["family_share"]["grasp"])
    rand = np.asarray(summary["strategies"]["random"]["family_share"]["grasp"])
    assert share[:3].mean() > rand[:3].mean()
