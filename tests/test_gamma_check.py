"""γ's informativeness check: in-sample accuracy per family on the bootstrap's own data."""
import json

import jax
import jax.numpy as jnp
import numpy as np

from learner_fixtures import state
from lppa_jax import effects, evaluation
from lppa_jax.worlds.robot import effect as reach_effect


def test_in_sample_accuracy_jit_vmap_and_rule():
    s0, s1 = state(0), state(1)
    acc = jax.jit(evaluation.in_sample_accuracy)(s0)
    acc_np, used = np.asarray(acc), np.asarray(s0.regions.used)
    assert np.all(np.isnan(acc_np[~used])) and np.all((acc_np[used] >= 0) & (acc_np[used] <= 1))
    pos, tilt, mask = evaluation.in_sample_errors(s0, jnp.asarray(0))
    ok = np.asarray(effects.within_tolerance(pos, tilt, s0.params.pos_tol, s0.params.tilt_tol)) & np.asarray(mask)
    np.testing.assert_allclose(acc[0], ok.sum() / np.asarray(mask).sum(), rtol=1e-6)
    batched = jax.jit(jax.vmap(evaluation.in_sample_accuracy))(jax.tree.map(lambda *x: jnp.stack(x), s0, s1))
    np.testing.assert_allclose(batched[1], evaluation.in_sample_accuracy(s1), rtol=1e-6, equal_nan=True)


def test_gamma_check_command_on_the_toy_world(tmp_path, capsys):
    from experiments import gamma_check

    out = tmp_path / "gamma.json"
    assert gamma_check.main(["--world", "toy", "--seeds", "2", "--bootstrap", "150", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "informative" in printed and "3.50 cm" in printed
    r = json.loads(out.read_text())
    assert abs(r["pos_tol"] - reach_effect.UNITS.position) < 1e-7 and len(r["per_seed"]) == 2
    for seed in r["per_seed"]:
        for fam in list(seed["families"].values()) + list(seed["categories"].values()):
            assert 0 <= fam["accuracy"] <= min(fam["position_ok"], fam["tilt_ok"]) <= 1 and fam["n"] > 0
    assert isinstance(r["informative"], bool)
    assert gamma_check.main(["--world", "toy", "--seeds", "1", "--bootstrap", "150", "--pos-tol", "10"]) == 0
    assert "position 1000.00 cm" in capsys.readouterr().out
