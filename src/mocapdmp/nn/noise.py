"""Input corruption for denoising training (in normalised space).

Each noise returns the corrupted frames and the 0/1 mask of what stayed
observed (all ones for additive noise). Inputs are clean at evaluation:
the corruption is only applied while training.

- ``masking``: each value is dropped (zeroed) with probability ``p`` (the research: 0.05).
- ``gaussian``: adds N(0, p^2).
- ``salt-pepper``: with probability ``p`` a value is set to the channel's
  training minimum or maximum (-/+ ``extreme`` in normalised units).
- ``limbs``: each frame loses, with probability ``p``, every channel of one
  group chosen at random (a bone or a named group such as the right leg),
  which is what reconstructing a missing limb needs.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch

from ..core.errors import ConfigError, UnknownNameError

NoiseFn = Callable[..., tuple[torch.Tensor, torch.Tensor]]


def _masking(x: torch.Tensor, p: float, generator: torch.Generator | None, **_: object) -> tuple[torch.Tensor, torch.Tensor]:
    keep = (torch.rand(x.shape, generator=generator, device=x.device) >= p).to(x.dtype)
    return x * keep, keep


def _gaussian(x: torch.Tensor, p: float, generator: torch.Generator | None, **_: object) -> tuple[torch.Tensor, torch.Tensor]:
    return x + p * torch.randn(x.shape, generator=generator, device=x.device, dtype=x.dtype), torch.ones_like(x)


def _salt_pepper(
    x: torch.Tensor, p: float, generator: torch.Generator | None, *, low: torch.Tensor, high: torch.Tensor, **_: object
) -> tuple[torch.Tensor, torch.Tensor]:
    u = torch.rand(x.shape, generator=generator, device=x.device)
    hit = u < p
    salt = torch.rand(x.shape, generator=generator, device=x.device) < 0.5
    out = torch.where(hit & salt, high.expand_as(x), torch.where(hit, low.expand_as(x), x))
    return out, (~hit).to(x.dtype)


def _limbs(
    x: torch.Tensor, p: float, generator: torch.Generator | None, *, groups: torch.Tensor, **_: object
) -> tuple[torch.Tensor, torch.Tensor]:
    # groups: (G, C) 0/1 membership of each channel in each group
    frames = x.shape[:-1]
    hit = torch.rand(frames, generator=generator, device=x.device) < p
    which = torch.randint(0, groups.shape[0], frames, generator=generator, device=x.device)
    dropped = groups[which] * hit.unsqueeze(-1).to(groups.dtype)
    keep = (1.0 - dropped).to(x.dtype)
    return x * keep, keep


NOISES: dict[str, NoiseFn] = {
    "masking": _masking,
    "gaussian": _gaussian,
    "salt-pepper": _salt_pepper,
    "limbs": _limbs,
}


def check_noise(name: str | None, level: float) -> None:
    if name is None:
        return
    if name not in NOISES:
        raise UnknownNameError("noise", name, NOISES)
    top = 1.0 if name == "limbs" else 1.0 - 1e-9  # every frame may lose a limb, not every value
    if name != "gaussian" and not 0.0 <= level <= top:
        raise ConfigError(f"--noise-level must be in [0, 1{']' if name == 'limbs' else ')'} for {name} noise, got {level}")
    if level < 0:
        raise ConfigError(f"--noise-level must be non-negative, got {level}")


def corrupt(
    name: str,
    x: torch.Tensor,
    p: float,
    *,
    generator: torch.Generator | None = None,
    groups: torch.Tensor | None = None,
    low: torch.Tensor | None = None,
    high: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Corrupt frames ``x`` (..., C) by noise ``name`` at level ``p``; returns ``(noisy, mask)``."""
    check_noise(name, p)
    if name == "limbs" and groups is None:
        raise ConfigError("limbs noise needs the channel groups")
    return NOISES[name](x, p, generator, groups=groups, low=low, high=high)


def group_matrix(channels: Sequence[str], groups: Sequence[Sequence[str]]) -> torch.Tensor:
    """(G, C) 0/1 membership for channel-name groups (empty groups dropped)."""
    index = {c: i for i, c in enumerate(channels)}
    rows = []
    for g in groups:
        row = torch.zeros(len(channels))
        for c in g:
            if c in index:
                row[index[c]] = 1.0
        if row.any():
            rows.append(row)
    if not rows:
        raise ConfigError("no channel group to drop")
    return torch.stack(rows)
