"""The learning-progress family beside LPPA (docs/design/peers.md): R-IAC (Baranes & Oudeyer 2009) and ALP-GMM
(Portelas, Colas, Hofmann & Oudeyer 2019), as pure, fixed-shape JAX functions.

* ``riac``   — interest = |Δ competence| over a window, splits by the largest interest gap between the
               children, multi-resolution region choice ∝ interest with random and near-error modes;
* ``alpgmm`` — ALP against the nearest earlier interaction, a Gaussian mixture over (parameters, ALP)
               refitted every N interactions, components chosen ∝ mean ALP, a share of random actions;
* ``common`` — the competence signal (the forward model's scaled prediction error) and proportional choice.

* ``hooks``  — their part of the learner state and what ``learner.ask`` / ``tell`` do with it (strategies
               ``RIAC`` / ``ALPGMM``; docs/design/peers.md, "Integration").  (The package is ``peers``, not ``strategies``: a package of that
name would shadow the existing ``lppa_jax/learner/strategies.py`` module, which the learner and driver import.)
"""
from lppa_jax.peers import alpgmm, riac
from lppa_jax.peers.common import prediction_error, proportional_choice

__all__ = ["alpgmm", "riac", "prediction_error", "proportional_choice"]
