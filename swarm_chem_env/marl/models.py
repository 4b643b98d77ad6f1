"""Shared-parameter policy and critic networks for the swarm's observation rows (torch).

One network serves every robot (parameter sharing, as in JaxMARL's and BenchMARL's IPPO/MAPPO);
the species is in the row's one-hot. A row is ``[own (15) | walls (8) | K neighbour slots of
11]`` (:class:`~swarm_chem_env.physics.observation.ObsLayout`, S = 4). Two encoders:

- ``"mlp"``: an MLP over the whole padded row (its input size fixes K);
- ``"deepsets"``: a permutation-invariant neighbour encoder (Zaheer et al. 2017; the
  mean-embedding swarm policies of Hüttenrauch et al., JMLR 2019): each occupied slot through
  φ, mean-pooled over the occupied slots, concatenated with the own block's embedding and the
  neighbour count, then ρ. It reads any K, so a policy trained with K = 16 on a mini task
  runs unchanged on another swarm size or K.

Critics (training only, so always the cheap MLP encoder): ``"local"`` (IPPO: V(o_i)) or
``"central"`` (MAPPO: V(o_i, mean_j e(o_j)) — each robot's embedding with the team's mean
embedding; a permutation-invariant centralised critic that, unlike concatenation, does not fix
the team size).

Actors output a ``TanhNormal`` over [−v_max, v_max]² (:func:`actor_head`): loc from the network,
log-std a state-independent parameter, so behaviour cloning fits the mean alone.
"""

from __future__ import annotations

from pathlib import Path

import torch
from torch import nn

__all__ = ["ENCODERS", "CRITICS", "RowSplit", "make_encoder", "PolicyNet", "CriticNet",
           "save_policy", "load_policy"]

ENCODERS = ("mlp", "deepsets")
CRITICS = ("local", "central")


class RowSplit:
    """Where the own block, the walls and the neighbour slots sit in a row (S = 4 layout)."""

    OWN = 23  # own velocity, type, bonds used/free, saturated (15) + square walls (8)
    SLOT = 11  # mask, dx, dy, dvx, dvy, type one-hot (4), in-my-partition, saturated

    @classmethod
    def slots(cls, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        own = obs[..., :cls.OWN]
        k = (obs.shape[-1] - cls.OWN) // cls.SLOT
        nbr = obs[..., cls.OWN:cls.OWN + k * cls.SLOT].reshape(*obs.shape[:-1], k, cls.SLOT)
        return own, nbr


def _mlp(n_in: int, hidden: int, n_out: int, layers: int = 2) -> nn.Sequential:
    mods: list[nn.Module] = []
    d = n_in
    for _ in range(layers):
        mods += [nn.Linear(d, hidden), nn.Tanh()]
        d = hidden
    mods.append(nn.Linear(d, n_out))
    return nn.Sequential(*mods)


class MLPEncoder(nn.Module):
    """The padded row through an MLP: ``(..., D) -> (..., hidden)``."""

    def __init__(self, obs_dim: int, hidden: int):
        super().__init__()
        self.net = nn.Sequential(_mlp(obs_dim, hidden, hidden, layers=1), nn.Tanh())
        self.out_dim = hidden

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)


class DeepSetsEncoder(nn.Module):
    """φ(slot) mean-pooled over the occupied slots, with the own block and the slot count (see
    the module docstring). φ is one layer: the pooled tensor (rows × K × hidden) is the cost."""

    def __init__(self, hidden: int):
        super().__init__()
        self.phi = nn.Sequential(nn.Linear(RowSplit.SLOT, hidden), nn.Tanh())
        self.own = nn.Sequential(nn.Linear(RowSplit.OWN, hidden), nn.Tanh())
        self.out_dim = 2 * hidden + 1

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        own, nbr = RowSplit.slots(obs)
        mask = nbr[..., :1]  # (..., K, 1): 1 for an occupied slot
        count = mask.sum(-2)
        mean = (self.phi(nbr) * mask).sum(-2) / count.clamp(min=1.0)
        return torch.cat([self.own(own), mean, count / 8.0], dim=-1)


def make_encoder(kind: str, obs_dim: int, hidden: int) -> nn.Module:
    if kind == "mlp":
        return MLPEncoder(obs_dim, hidden)
    if kind == "deepsets":
        return DeepSetsEncoder(hidden)
    raise ValueError(f"encoder: expected one of {list(ENCODERS)}, found {kind!r}")


class PolicyNet(nn.Module):
    """Row -> (loc (…, 2), scale (…, 2)) of the actor's TanhNormal; log-std is one parameter."""

    def __init__(self, encoder: str, obs_dim: int, hidden: int = 64, log_std: float = -1.0):
        super().__init__()
        self.encoder_kind, self.obs_dim, self.hidden = encoder, int(obs_dim), int(hidden)
        self.encoder = make_encoder(encoder, obs_dim, hidden)
        self.head = _mlp(self.encoder.out_dim, hidden, 2, layers=1)
        self.log_std = nn.Parameter(torch.full((2,), float(log_std)))

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        loc = self.head(self.encoder(obs))
        scale = self.log_std.clamp(-5.0, 1.0).exp().expand_as(loc)
        return loc, scale

    def mean_action(self, obs: torch.Tensor, v_max: float) -> torch.Tensor:
        """The deterministic action: the TanhNormal's location squashed into the box."""
        return v_max * torch.tanh(self.head(self.encoder(obs)))


class CriticNet(nn.Module):
    """Per-robot value: local V(o_i) or central V(o_i, mean over the team) (see module)."""

    def __init__(self, obs_dim: int, hidden: int = 64, kind: str = "local"):
        super().__init__()
        if kind not in CRITICS:
            raise ValueError(f"critic: expected one of {list(CRITICS)}, found {kind!r}")
        self.kind = kind
        self.encoder = make_encoder("mlp", obs_dim, hidden)
        d = self.encoder.out_dim * (2 if kind == "central" else 1)
        self.head = _mlp(d, hidden, 1, layers=1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        e = self.encoder(obs)  # (..., n_agents, d)
        if self.kind == "central":
            e = torch.cat([e, e.mean(-2, keepdim=True).expand_as(e)], dim=-1)
        return self.head(e)


def save_policy(path, net: PolicyNet, task: str, encoder: str, meta: dict) -> Path:
    """A policy checkpoint: the network's weights and what rebuilds it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"state_dict": net.state_dict(), "task": task, "encoder": encoder,
                "obs_dim": net.obs_dim, "hidden": net.hidden, "meta": meta}, path)
    return path


def load_policy(path) -> tuple[PolicyNet, dict]:
    """``(PolicyNet, checkpoint dict)`` from :func:`save_policy`'s file."""
    ck = torch.load(Path(path), map_location="cpu", weights_only=False)
    net = PolicyNet(ck["encoder"], ck["obs_dim"], ck["hidden"])
    net.load_state_dict(ck["state_dict"])
    net.eval()
    return net, ck
