"""The preliminary study of thesis chapter 5: predicting the target of an observed reach.

Modules: `trajectories` (§5.2.1 parabolic reaches, §5.2.3 sliding windows and the 80/20 split), `posture`
(§5.2.2 rendered grasp/push hand images, convolutional autoencoder, t-SNE), `networks` (§5.2.3 next-point
and target-point LSTMs, the four-network developmental variance schedule of Fig. 5.3, Fig. 5.5 b errors).
"""
