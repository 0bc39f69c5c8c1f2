"""Hand-posture features of the preliminary study (thesis §5.2.2, Fig. 5.4).

The thesis's image set (Sebastian Marcel's hand postures, 500 training and 100 test images per posture,
120x120x3, reduced to 28x28) is not available.  We render its two classes with a three-finger gripper
(`assets/preliminary_hand.xml`) and MuJoCo's offscreen renderer:

* grasp posture: fingers curled around (flexed towards each other), palm and its pads facing the camera;
* push posture: fingers nearly straight, the back of the hand facing the camera;

each under a random viewpoint (azimuth within ±40° of a canonical view, elevation 40–85° onto the palm
or the back, distance, look-at jitter), random lighting (direction and
intensity of a directional key light, head-light ambient) and random shading of the links, at 112x112
(= 4 x 28) and block-averaged to 28x28x3.  Where no OpenGL context can be made, `render_posture_images`
falls back to `procedural_image`, a documented 2-D substitute drawn with signed distances in JAX, and says
so (a warning and `PostureImages.source`).

The images go through a convolutional autoencoder (flax NNX) to a 32-D code, then through t-SNE
(scikit-learn) to 2-D.  t-SNE has no transform for new points, so we fit it *once on all images* (training
and test images together, transductively), as the thesis's test-set plot of Fig. 5.4 must have been made;
the autoencoder itself is trained on the training images only.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import nnx

from lppa_jax.gl import prefer_egl
from lppa_jax.preliminary.trajectories import GRASP, PUSH

HAND_XML = os.path.join(os.path.dirname(__file__), "..", "..", "assets", "preliminary_hand.xml")


@dataclasses.dataclass(frozen=True)
class PostureConfig:
    """Image set and autoencoder settings; the counts and sizes are the thesis's (§5.2.2)."""

    n_train_per_class: int = 500
    n_test_per_class: int = 100
    image_size: int = 28  # the thesis's 28x28
    render_scale: int = 4  # render at image_size * render_scale, then block-average
    code_dim: int = 32  # the thesis's 32x1 code
    ae_epochs: int = 30
    ae_batch_size: int = 50
    ae_learning_rate: float = 2e-3
    tsne_perplexity: float = 30.0
    azimuth_range: float = 40.0  # camera azimuth within +- this many degrees of the canonical view
    tsne_max_iter: int = 1000  # scikit-learn's default; >= 250

    def __post_init__(self):
        for name in ("n_train_per_class", "n_test_per_class", "image_size", "render_scale", "code_dim",
                     "ae_epochs", "ae_batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.tsne_max_iter < 250:
            raise ValueError(f"tsne_max_iter must be >= 250 (scikit-learn), got {self.tsne_max_iter}")
        if self.image_size % 4:
            raise ValueError(f"image_size must be a multiple of 4 (two stride-2 convolutions), got {self.image_size}")
        if self.ae_batch_size > 2 * self.n_train_per_class:
            raise ValueError(f"ae_batch_size must be <= the number of training images "
                             f"{2 * self.n_train_per_class}, got {self.ae_batch_size}")


class PostureImages(NamedTuple):
    images: np.ndarray  # (n, image_size, image_size, 3) float32 in [0, 1]
    labels: np.ndarray  # (n,) int32, GRASP or PUSH
    is_test: np.ndarray  # (n,) bool
    source: str  # "mujoco" or "procedural"


# ----------------------------------------------------------------------------------------------------------
# MuJoCo rendering


def _finger_angles(rng: np.random.Generator, posture: int) -> np.ndarray:
    """9 joint angles (3 fingers x 3 phalanges): curled around for grasp, nearly straight for push."""
    if posture == GRASP:
        return rng.uniform(0.35, 0.75, 9)
    return rng.uniform(-0.15, 0.25, 9)


def render_mujoco_images(key: jax.Array, labels: np.ndarray, config: PostureConfig) -> np.ndarray:
    """Render one image per label with MuJoCo's offscreen renderer; raises if no GL context can be made."""
    prefer_egl()
    import mujoco

    rng = np.random.default_rng(np.asarray(jax.random.key_data(key)).ravel().tolist())
    model = mujoco.MjModel.from_xml_path(os.path.abspath(HAND_XML))
    data = mujoco.MjData(model)
    size = config.image_size * config.render_scale
    base_rgba = model.geom_rgba.copy()
    images = np.empty((len(labels), config.image_size, config.image_size, 3), np.float32)
    with mujoco.Renderer(model, size, size) as renderer:
        camera = mujoco.MjvCamera()
        for i, posture in enumerate(labels):
            data.qpos[:] = _finger_angles(rng, int(posture))
            mujoco.mj_kinematics(model, data)
            # viewpoint: the palm side (+z) is seen from above for grasp, the back from below for push
            # (the hand stays roughly upright in the image, as the thesis's photographed hands do: a full
            # 360-degree azimuth makes the in-plane rotation, not the posture, the largest image variation)
            elevation = rng.uniform(40.0, 85.0)
            camera.elevation = -elevation if posture == GRASP else elevation
            camera.azimuth = 90.0 + rng.uniform(-config.azimuth_range, config.azimuth_range)
            camera.distance = rng.uniform(0.28, 0.42)
            camera.lookat[:] = np.array([0.0, 0.0, 0.04]) + rng.normal(0.0, 0.012, 3)
            # lighting: a random directional key light and head-light level
            direction = rng.normal(size=3)
            direction[2] = -abs(direction[2]) - 0.3
            model.light_dir[0] = direction / np.linalg.norm(direction)
            model.light_diffuse[0] = rng.uniform(0.2, 0.8)
            model.vis.headlight.ambient[:] = rng.uniform(0.1, 0.4)
            model.vis.headlight.diffuse[:] = rng.uniform(0.2, 0.6)
            # shading: each geom's colour scaled by a random factor
            model.geom_rgba[:, :3] = np.clip(base_rgba[:, :3] * rng.uniform(0.7, 1.3, (model.ngeom, 1)), 0, 1)
            renderer.update_scene(data, camera)
            pixels = renderer.render().astype(np.float32) / 255.0
            s, r = config.image_size, config.render_scale
            images[i] = pixels.reshape(s, r, s, r, 3).mean(axis=(1, 3))
    return images


# ----------------------------------------------------------------------------------------------------------
# Procedural substitute (no GL)


def _capsule_distance(p: jax.Array, a: jax.Array, b: jax.Array) -> jax.Array:
    """Distance from points p (..., 2) to the segment a-b."""
    ab = b - a
    t = jnp.clip(jnp.sum((p - a) * ab, -1) / jnp.sum(ab * ab), 0.0, 1.0)
    return jnp.linalg.norm(p - a - t[..., None] * ab, axis=-1)


def procedural_image(key: jax.Array, posture: jax.Array, image_size: int = 28) -> jax.Array:
    """A 2-D stand-in for a rendered hand, used only where MuJoCo cannot open a GL context.

    A grey palm capsule with three fingers of three segments, two on one side facing one on the other: for
    grasp the segments turn inwards (curled around) and a dark palm pad is visible; for push the fingers are
    nearly straight and no pad is seen (the back of the hand).  Random rotation, scale, offset, brightness
    and pixel noise play the part of viewpoint and lighting.  Pure JAX: jit and vmap over (key, posture).
    Returns (image_size, image_size, 3) float32 in [0, 1].
    """
    k_rot, k_scale, k_shift, k_light, k_bend, k_noise = jax.random.split(key, 6)
    grasp = posture == GRASP
    angle = jax.random.uniform(k_rot, (), minval=0.0, maxval=2 * jnp.pi)
    scale = jax.random.uniform(k_scale, (), minval=0.8, maxval=1.15)
    shift = jax.random.uniform(k_shift, (2,), minval=-0.08, maxval=0.08)
    light = jax.random.uniform(k_light, (), minval=0.5, maxval=1.0)
    bend = jnp.where(grasp, jax.random.uniform(k_bend, (), minval=0.5, maxval=0.8),
                     jax.random.uniform(k_bend, (), minval=-0.1, maxval=0.15))
    grid = (jnp.arange(image_size) + 0.5) / image_size * 2.0 - 1.0
    yy, xx = jnp.meshgrid(grid, grid, indexing="ij")
    rotation = jnp.array([[jnp.cos(angle), -jnp.sin(angle)], [jnp.sin(angle), jnp.cos(angle)]])
    p = (jnp.stack([xx, yy], -1) - shift) @ rotation / scale
    palm = _capsule_distance(p, jnp.array([-0.25, 0.0]), jnp.array([0.25, 0.0])) - 0.22
    fingers = []
    # (root, base heading angle, turn sign): two fingers at +y pointing +y, the thumb at -y pointing -y;
    # each segment turns `bend` further than the last, so grasp fingers hook round and push fingers stay straight
    for root, base, turn in (((-0.25, 0.2), jnp.pi / 2, -1.0), ((0.25, 0.2), jnp.pi / 2, 1.0),
                             ((0.0, -0.2), -jnp.pi / 2, 1.0)):
        joint = jnp.array(root)
        for k, length in enumerate((0.28, 0.22, 0.18)):
            heading = base + turn * bend * (k + 1)
            end = joint + length * jnp.array([jnp.cos(heading), jnp.sin(heading)])
            fingers.append(_capsule_distance(p, joint, end) - 0.06)
            joint = end
    hand = jnp.minimum(palm, jnp.min(jnp.stack(fingers), 0))
    pad = jnp.linalg.norm(p / jnp.array([0.35, 0.18]), axis=-1) - 1.0
    body = jax.nn.sigmoid(-hand * 40.0)
    pad_mask = jax.nn.sigmoid(-pad * 20.0) * grasp
    grey = light * (0.75 - 0.55 * pad_mask) * body
    image = jnp.stack([grey, grey, grey * 1.05], -1)
    image = image + 0.03 * jax.random.normal(k_noise, image.shape)
    return jnp.clip(image, 0.0, 1.0).astype(jnp.float32)


def render_posture_images(key: jax.Array, config: PostureConfig, backend: str = "auto") -> PostureImages:
    """The two posture image sets (train and test), balanced, rendered with MuJoCo or procedurally.

    backend: "mujoco", "procedural" or "auto" (MuJoCo, falling back to procedural with a warning).
    """
    if backend not in ("auto", "mujoco", "procedural"):
        raise ValueError(f"backend must be 'auto', 'mujoco' or 'procedural', got {backend!r}")
    n_train, n_test = config.n_train_per_class, config.n_test_per_class
    labels = np.concatenate([np.repeat([GRASP, PUSH], n_train), np.repeat([GRASP, PUSH], n_test)]).astype(np.int32)
    is_test = np.concatenate([np.zeros(2 * n_train, bool), np.ones(2 * n_test, bool)])
    source = "procedural"
    if backend in ("auto", "mujoco"):
        try:
            images = render_mujoco_images(key, labels, config)
            source = "mujoco"
        except Exception as error:  # no GL context (mujoco.FatalError, RuntimeError, ImportError, ...)
            if backend == "mujoco":
                raise
            warnings.warn(f"MuJoCo offscreen rendering unavailable ({type(error).__name__}: {error}); "
                          "using the procedural 2-D hand substitute (lppa_jax.preliminary.posture.procedural_image)")
    if source == "procedural":
        keys = jax.random.split(key, len(labels))
        images = np.asarray(jax.jit(jax.vmap(procedural_image, in_axes=(0, 0, None)), static_argnums=2)(
            keys, jnp.asarray(labels), config.image_size))
    return PostureImages(images, labels, is_test, source)


# ----------------------------------------------------------------------------------------------------------
# Convolutional autoencoder (flax NNX) to a 32-D code


class ConvAutoencoder(nnx.Module):
    """28x28x3 -> conv 16 (stride 2) -> conv 32 (stride 2) -> linear 32-D code -> mirrored decoder."""

    def __init__(self, image_size: int, code_dim: int, *, rngs: nnx.Rngs):
        self.reduced = image_size // 4
        flat = self.reduced * self.reduced * 32
        self.conv1 = nnx.Conv(3, 16, (3, 3), strides=2, rngs=rngs)
        self.conv2 = nnx.Conv(16, 32, (3, 3), strides=2, rngs=rngs)
        self.to_code = nnx.Linear(flat, code_dim, rngs=rngs)
        self.from_code = nnx.Linear(code_dim, flat, rngs=rngs)
        self.deconv1 = nnx.ConvTranspose(32, 16, (3, 3), strides=2, rngs=rngs)
        self.deconv2 = nnx.ConvTranspose(16, 3, (3, 3), strides=2, rngs=rngs)

    def encode(self, images: jax.Array) -> jax.Array:
        """(b, s, s, 3) -> (b, code_dim)."""
        h = nnx.relu(self.conv1(images))
        h = nnx.relu(self.conv2(h))
        return self.to_code(h.reshape(h.shape[0], -1))

    def decode(self, codes: jax.Array) -> jax.Array:
        """(b, code_dim) -> (b, s, s, 3) in [0, 1]."""
        h = nnx.relu(self.from_code(codes)).reshape(codes.shape[0], self.reduced, self.reduced, 32)
        h = nnx.relu(self.deconv1(h))
        return nnx.sigmoid(self.deconv2(h))

    def __call__(self, images: jax.Array) -> jax.Array:
        return self.decode(self.encode(images))


def autoencoder_graphdef(config: PostureConfig) -> nnx.GraphDef:
    """The (static) structure of the autoencoder, without allocating its parameters."""
    graphdef, _ = nnx.split(nnx.eval_shape(lambda: ConvAutoencoder(config.image_size, config.code_dim,
                                                                   rngs=nnx.Rngs(0))))
    return graphdef


def init_autoencoder(key: jax.Array, config: PostureConfig) -> nnx.State:
    """Autoencoder parameters (an nnx.State pytree)."""
    _, params = nnx.split(ConvAutoencoder(config.image_size, config.code_dim, rngs=nnx.Rngs(key)))
    return params


def reconstruction_loss(params: nnx.State, graphdef: nnx.GraphDef, images: jax.Array) -> jax.Array:
    """Mean squared pixel error of the reconstruction."""
    model = nnx.merge(graphdef, params)
    return jnp.mean((model(images) - images) ** 2)


def encode(params: nnx.State, graphdef: nnx.GraphDef, images: jax.Array) -> jax.Array:
    """(n, s, s, 3) -> (n, code_dim) codes."""
    return nnx.merge(graphdef, params).encode(images)


def train_autoencoder(key: jax.Array, images: jax.Array, config: PostureConfig) -> tuple[nnx.State, jax.Array]:
    """Adam on the reconstruction loss, `ae_epochs` epochs of shuffled mini-batches: (params, loss per epoch).

    One jitted function: epochs and batches are nested `lax.scan`s.
    """
    graphdef = autoencoder_graphdef(config)
    optimizer = optax.adam(config.ae_learning_rate)
    n_batches = images.shape[0] // config.ae_batch_size
    key_init, key_epochs = jax.random.split(key)
    params = init_autoencoder(key_init, config)

    def batch_step(carry, batch):
        params, opt_state = carry
        loss, grads = jax.value_and_grad(reconstruction_loss)(params, graphdef, batch)
        updates, opt_state = optimizer.update(grads, opt_state, params)
        return (optax.apply_updates(params, updates), opt_state), loss

    def epoch_step(carry, key_epoch):
        order = jax.random.permutation(key_epoch, images.shape[0])[: n_batches * config.ae_batch_size]
        batches = images[order].reshape(n_batches, config.ae_batch_size, *images.shape[1:])
        carry, losses = jax.lax.scan(batch_step, carry, batches)
        return carry, losses.mean()

    @jax.jit
    def run(params, keys):
        (params, _), losses = jax.lax.scan(epoch_step, (params, optimizer.init(params)), keys)
        return params, losses

    return run(params, jax.random.split(key_epochs, config.ae_epochs))


# ----------------------------------------------------------------------------------------------------------
# t-SNE and separation


def tsne_embed(codes: np.ndarray, seed: int, perplexity: float, max_iter: int = 1000) -> np.ndarray:
    """scikit-learn t-SNE of all codes at once (it cannot embed new points): (n, code_dim) -> (n, 2)."""
    from sklearn.manifold import TSNE

    perplexity = min(perplexity, (len(codes) - 1) / 3.0)
    return TSNE(n_components=2, perplexity=perplexity, init="pca", random_state=seed,
                max_iter=max_iter).fit_transform(
        np.asarray(codes, np.float64)).astype(np.float32)


def separation_scores(features: np.ndarray, labels: np.ndarray, seed: int = 0) -> dict[str, float]:
    """How well two classes separate: 5-fold 5-NN and logistic-regression accuracy, and silhouette."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.metrics import silhouette_score
    from sklearn.model_selection import StratifiedKFold, cross_val_score
    from sklearn.neighbors import KNeighborsClassifier
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    folds = StratifiedKFold(n_splits=min(5, int(np.bincount(labels).min())), shuffle=True, random_state=seed)
    knn = cross_val_score(KNeighborsClassifier(5), features, labels, cv=folds).mean()
    linear = cross_val_score(make_pipeline(StandardScaler(), LogisticRegression(max_iter=1000)),
                             features, labels, cv=folds).mean()
    return {"knn_accuracy": float(knn), "linear_accuracy": float(linear),
            "silhouette": float(silhouette_score(features, labels))}


def standardize(features: np.ndarray) -> np.ndarray:
    """Zero mean, unit standard deviation per column (the t-SNE axes have arbitrary scale)."""
    return ((features - features.mean(0)) / (features.std(0) + 1e-8)).astype(np.float32)
