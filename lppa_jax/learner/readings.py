"""The values of the learner's open readings (docs/design/learner.md, "Open readings"): what §6.2–§6.4 leave
open, each a traced ``LearnerParams`` field, named here so that every module reads one set of constants."""

__all__ = ["VISIT_CLOCK", "INTERACTION_CLOCK", "ACTION_UNIFORM", "LATENT_UNIFORM", "GAMMA_PREDICTION",
           "GAMMA_RESCORED", "GAMMA_HELDOUT", "GAMMA_ESTIMATORS", "TRACED_READINGS"]

# The γ clock (LearnerParams.gamma_clock): γ_i indexed by the region's own visits, or by every interaction.
VISIT_CLOCK, INTERACTION_CLOCK = 0, 1
# The in-box sampling (LearnerParams.sampling): uniform actions whose latent image falls in the box, or the
# candidate nearest a uniform point of the box.
ACTION_UNIFORM, LATENT_UNIFORM = 0, 1
# What one γ value is (LearnerParams.gamma_estimator; docs/design/learner.md, "What γ is"): the executed
# interaction's prediction, correct or not; the ratio of correct predictions of the region's model re-scored
# on every interaction the region has explored; that model scored on the held-out interactions in the region
# (an oracle the robot of §6.3 could not have).
GAMMA_PREDICTION, GAMMA_RESCORED, GAMMA_HELDOUT = 0, 1, 2
GAMMA_ESTIMATORS = {GAMMA_PREDICTION: "prediction", GAMMA_RESCORED: "rescored", GAMMA_HELDOUT: "held-out oracle"}
# The readings whose alternative costs work: traced only where LearnerConfig.readings names them (field: default).
TRACED_READINGS = {"gamma_clock": VISIT_CLOCK, "sampling": ACTION_UNIFORM, "gamma_estimator": GAMMA_PREDICTION}
