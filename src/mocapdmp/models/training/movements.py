"""Fitting a model's movements in its codec's space: every trainer's last step."""

from __future__ import annotations

from ..codec import Codec
from ..config import TrainConfig
from ..data import LabelData, TrainingData
from ..movements import Movement, MovementSet
from ..periodic import Rhythm, fit_dmp, label_rhythms, movement_extras


def fit_movement(codec: Codec, data: TrainingData, config: TrainConfig, lab: LabelData, rhythm: Rhythm | None) -> Movement:
    """A movement's DMP fitted in ``codec``'s space, with what a rhythmic movement keeps beside it.

    ``rhythm`` (:func:`mocapdmp.models.periodic.label_rhythms`): the demonstrations'
    periods and phases for a rhythmic DMP, None for a discrete one.
    """
    dmp = fit_dmp(config, lab, codec.encode, rhythm)
    extras = movement_extras(lab, dmp, data.channels, data.skeleton, codec.encode, codec.decode)
    return Movement(
        label=lab.label, dmp=dmp, fill=lab.fill, names=lab.names, distribution=extras.distribution,
        limit_excess=extras.limit_excess, metric=extras.metric, tempo=extras.tempo,
    )  # fmt: skip


def fit_movements(codec: Codec, data: TrainingData, config: TrainConfig) -> MovementSet:
    """Every movement of ``data`` fitted in ``codec``'s space (``--dmp auto`` decides each one's DMP type)."""
    rhythms = label_rhythms(data, config)
    return MovementSet((lab.label, fit_movement(codec, data, config, lab, rhythms[lab.label])) for lab in data.labels)
