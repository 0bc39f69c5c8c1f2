"""The sweep driver (thesis §6.2–§6.4, §8.2): seeds × grid points × strategies advance together.

One module per responsibility (``lppa_jax.experiment`` re-exports the public names):

* ``config``     — ``ExperimentConfig`` (the one validator) and the host-side ``Schedule`` of chunk boundaries;
* ``worlds``     — the two kinds of world (``JaxWorld`` pure, ``HostWorld`` a host callable) and the one
                   numbering of world calls and master keys;
* ``state``      — the state types (``StepRecord``, ``ExperimentState``, ``ExperimentResult``), the host
                   set-up (test set, bootstraps, learner init), the one state constructor and its template;
* ``step``       — the one loop step, ask → world → tell, used by both drivers;
* ``boundary``   — what happens between chunks: generalisation error, hand-model retraining;
* ``codec``      — the checkpoint codec (the state as plain arrays + the bootstrap results);
* ``run``        — ``run_experiment``: the pure driver (``lax.scan`` chunks) and the host driver (a Python
                   loop around jitted halves), both calling ``step.step``.

Summaries and the runs.npz schema are ``lppa_jax.results.summary``.
"""
