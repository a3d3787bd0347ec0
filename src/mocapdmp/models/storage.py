"""A model as checkpoint data and back: the mapping beside the file formats.

:func:`to_checkpoint` turns a :class:`~.model.Model` into a
:class:`~mocapdmp.core.checkpoint.Checkpoint` (arrays, numbers, strings
and a JSON config; :mod:`mocapdmp.io.checkpoint` lays it out in HDF5) and
:func:`from_checkpoint` rebuilds it, the codec by the kind's registered
class (:mod:`.registry`). The layout:

- ``params``: the codec's arrays (``network.*``, ``components``), the
  training state (``layer.*``, ``optimizer.*``, ``steps_done``), the
  training frames, and the grounding's floor (``ground.*``);
- ``normaliser``: ``mean`` and ``std`` of the modelled channels;
- one movement group per label: its DMP (:func:`mocapdmp.dmp.dmp_state`),
  ``fill``, ``names``, the distribution, ``limit_excess``, ``metric``, and
  the grounding's travel DMP and training physics (``root.*``, ``physics.*``).
"""

from __future__ import annotations

import numpy as np

from ..core.checkpoint import Checkpoint, MovementState
from ..core.errors import ConfigError, FileFormatError
from ..dmp import dmp_from_state, dmp_state
from ..dynamics import summary as dynamics_summary
from ..dmp.distribution import WeightDistribution
from ..dmp.tempo import Tempo
from .channelmap import ChannelMap
from .config import TrainConfig
from .grounding import Grounding
from .model import Model, TrainingState, channel_statistics
from .movements import Movement, MovementSet
from .registry import KINDS

LAYER_PREFIX, OPTIMIZER_PREFIX = "layer.", "optimizer."
MOVEMENT_EXTRAS = ("limit_excess", "metric")


def to_checkpoint(model: Model) -> Checkpoint:
    """The checkpoint data of ``model`` (see the module docstring)."""
    movements = []
    for m in model.movements.values():
        arrays, attrs = dmp_state(m.dmp)
        arrays = {**arrays, "fill": m.fill, "names": np.array(m.names, dtype=object)}
        if m.distribution is not None:
            dist_arrays, dist_attrs = m.distribution.state()
            arrays.update(dist_arrays)
            attrs = {**attrs, **dist_attrs}
        for key in MOVEMENT_EXTRAS:
            if getattr(m, key) is not None:
                arrays[key] = getattr(m, key)
        if m.tempo is not None:
            tempo_arrays, tempo_attrs = m.tempo.state()
            arrays.update(tempo_arrays)
            attrs = {**attrs, **tempo_attrs}
        movements.append(MovementState(label=m.label, arrays=arrays, attrs=attrs))
    params = dict(model.codec.params()) if hasattr(model.codec, "params") else {}
    state = model.training
    params.update({LAYER_PREFIX + k: v for k, v in state.layer_params.items()})
    params.update({OPTIMIZER_PREFIX + k: v for k, v in state.optimizer_state.items()})
    if state.steps_done or state.layer_params or state.optimizer_state:
        params["steps_done"] = np.array(state.steps_done)
    if model.training_frames is not None:
        params["training_frames"] = np.asarray(model.training_frames)
    normaliser = {}
    if model.statistics is not None:
        normaliser = {"mean": np.asarray(model.statistics[0]), "std": np.asarray(model.statistics[1])}
    checkpoint = Checkpoint(
        kind=model.kind, config=model.config.to_json(), skeleton=model.skeleton, channels=model.channels,
        fill_channels=model.fill_channels, fps=model.fps, params=params, movements=tuple(movements),
        normaliser=normaliser, history=dict(model.history), coding=model.coding,
    )  # fmt: skip
    checkpoint = dynamics_summary.into_checkpoint(checkpoint, model.dynamics)
    return checkpoint if model.grounding is None else model.grounding.into(checkpoint)


def _movement(state: MovementState, n_channels: int) -> Movement:
    arrays = dict(state.arrays)
    fill = np.asarray(arrays.pop("fill"))
    names = tuple(n.decode() if isinstance(n, bytes) else str(n) for n in arrays.pop("names", np.array([])))
    try:
        distribution = WeightDistribution.from_state(arrays, state.attrs)
        tempo = Tempo.from_state(arrays, state.attrs)
    except (ConfigError, KeyError) as exc:
        raise FileFormatError(f"movement {state.label!r}: its distribution is damaged ({exc})") from None
    dmp = dmp_from_state(arrays, state.attrs)
    excess, metric = arrays.get("limit_excess"), arrays.get("metric")
    K = dmp.weights_.shape[1]
    if excess is not None and np.shape(excess) != (n_channels,):
        raise FileFormatError(f"movement {state.label!r}: limit_excess should have one value per channel")
    if metric is not None and np.shape(metric) != (K, K):
        raise FileFormatError(f"movement {state.label!r}: metric should have shape ({K}, {K})")
    if distribution is not None and distribution.mean.shape != ((dmp.weights_.shape[0] + 1) * K,):
        raise FileFormatError(f"movement {state.label!r}: its distribution does not fit its DMP")
    if tempo is not None and (distribution is None or tempo.loading.shape != (distribution.rank,)):
        raise FileFormatError(f"movement {state.label!r}: its tempo does not fit its distribution")
    return Movement(state.label, dmp, fill, names, distribution=distribution, limit_excess=excess, metric=metric,
                    tempo=tempo)  # fmt: skip


def from_checkpoint(checkpoint: Checkpoint) -> Model:
    """The model a checkpoint holds (its kind must be registered: :mod:`.registry`)."""
    config = TrainConfig.from_json(checkpoint.config)
    C = len(checkpoint.channels)
    movements = MovementSet((s.label, _movement(s, C)) for s in checkpoint.movements)
    params = checkpoint.params
    codec = KINDS.kind(checkpoint.kind).codec_class().restore(params, checkpoint.normaliser, config, C)
    frames = params.get("training_frames")
    if "mean" in checkpoint.normaliser and "std" in checkpoint.normaliser:
        statistics = (np.asarray(checkpoint.normaliser["mean"]), np.asarray(checkpoint.normaliser["std"]))
    else:
        statistics = None if frames is None else channel_statistics(frames)
    training = TrainingState(
        steps_done=int(params.get("steps_done", np.array(0))),
        layer_params={k[len(LAYER_PREFIX) :]: v for k, v in params.items() if k.startswith(LAYER_PREFIX)},
        optimizer_state={k[len(OPTIMIZER_PREFIX) :]: v for k, v in params.items() if k.startswith(OPTIMIZER_PREFIX)},
    )  # fmt: skip
    channel_map = ChannelMap(skeleton=checkpoint.skeleton, channels=tuple(checkpoint.channels),
                             fill_channels=tuple(checkpoint.fill_channels), coding=checkpoint.coding)  # fmt: skip
    return Model(
        kind=checkpoint.kind, config=config, map=channel_map, codec=codec, movements=movements,
        fps=float(checkpoint.fps), statistics=statistics, grounding=Grounding.from_checkpoint(checkpoint),
        training_frames=frames, history=dict(checkpoint.history), training=training,
        dynamics=dynamics_summary.from_checkpoint(checkpoint),
    )  # fmt: skip
