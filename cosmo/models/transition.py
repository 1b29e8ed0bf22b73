"""Global motion composition: goal-conditioned bi-directional interpolation
(COSMO paper, section 2.3).

States r_t (63 channels: positions in the ground frame of the first context
frame, normalised) are lifted to 256-d features by phi_enc and mapped back by
phi_dec (kernel-1 temporal convolutions, eq. 2.4). The forward predictor
phi_fpre rolls out P steps from the last 5 features of the clip before the gap,
conditioned on the first 5 of the clip after it (the goal); the backward
predictor phi_bpre (same architecture) rolls the reverse way (eq. 2.5). The two
are blended per step with c_p (eq. 2.6):

  paper:  c = p_hat + 0.1 * sigmoid(conv([f_fwd, f_bwd])),  p_hat in (-1, 1)
  convex: c = 0.9 * p_hat + 0.1 * sigmoid(conv(...)),        p_hat in (0, 1)

The paper's formula lets c leave [0, 1] (down to about -1), i.e. it
extrapolates instead of interpolating; `convex` keeps the same learned
correction but stays in (0, 1). Which one is the default is set by measurement
(see the training notes in the README / benchmarks). The same module gives the
paper's baselines by switches: `use_goal=False` (Baseline1 / Baseline3) and
`bidirectional=False` (Baseline1 / Baseline2).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal

import torch
from torch import nn

from cosmo.models.features import STATE_DIM

CONTEXT = 5
COEFFICIENT_MODES = ("convex", "paper")


@dataclass(frozen=True)
class TransitionConfig:
    """Architecture of the global composition network."""

    feature_dim: int = 256
    """Dimension of the lifted state features (the paper's 256)."""
    hidden: int = 128
    """Channels of the predictors' temporal convolutions."""
    gap: int = 40
    """P: frames predicted between the two context windows during training (the paper's 40); the longest gap trained."""
    coefficient: Literal["convex", "paper"] = "convex"
    """Blend coefficient formula: 'convex' (default, stays in (0, 1)) or 'paper'."""
    use_goal: bool = True
    """Condition each predictor on the other side's 5 frames (False: Baseline1/3)."""
    bidirectional: bool = True
    """Blend a backward prediction with the forward one (False: Baseline1/2)."""

    def __post_init__(self) -> None:
        if self.coefficient not in COEFFICIENT_MODES:
            raise ValueError(f"coefficient must be one of {COEFFICIENT_MODES}, got {self.coefficient!r}")

    def to_dict(self) -> dict:
        return asdict(self)


#: The switches each of the paper's Baseline1-3 turns off in COSMO's global network.
BASELINE_SWITCHES: dict[str, dict[str, bool]] = {
    "baseline1": {"use_goal": False, "bidirectional": False},
    "baseline2": {"bidirectional": False},
    "baseline3": {"use_goal": False},
}


class Predictor(nn.Module):
    """phi_fpre / phi_bpre: next feature from the last 5 (and the 5 goal features)."""

    def __init__(self, cfg: TransitionConfig):
        super().__init__()
        frames = 2 * CONTEXT if cfg.use_goal else CONTEXT
        self.use_goal = cfg.use_goal
        self.convs = nn.Sequential(
            nn.Conv1d(cfg.feature_dim, cfg.hidden, 3), nn.ReLU(),
            nn.Conv1d(cfg.hidden, cfg.hidden, 3), nn.ReLU(),
        )
        self.head = nn.Linear(cfg.hidden * (frames - 4), cfg.feature_dim)

    def forward(self, past: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """past, goal: (B, D, 5) -> next feature (B, D) (a residual step from the last)."""
        x = torch.cat([past, goal], dim=-1) if self.use_goal else past
        delta = self.head(self.convs(x).flatten(1))
        return torch.relu(past[..., -1] + delta)

    def rollout(self, past: torch.Tensor, goal: torch.Tensor, steps: int) -> torch.Tensor:
        """Recurrent P-step prediction: (B, D, 5) -> (B, D, steps)."""
        window, out = past, []
        for _ in range(steps):
            nxt = self(window, goal)
            out.append(nxt)
            window = torch.cat([window[..., 1:], nxt[..., None]], dim=-1)
        return torch.stack(out, dim=-1)


class TransitionModel(nn.Module):
    """phi_glo: fill a gap of P frames between two 5-frame contexts."""

    def __init__(self, cfg: TransitionConfig = TransitionConfig()):
        super().__init__()
        self.cfg = cfg
        d = cfg.feature_dim
        self.encoder = nn.Sequential(nn.Conv1d(STATE_DIM, d, 1), nn.ReLU())
        self.decoder = nn.Conv1d(d, STATE_DIM, 1)
        self.forward_predictor = Predictor(cfg)
        self.backward_predictor = Predictor(cfg) if cfg.bidirectional else None
        self.composer = nn.Conv1d(2 * d, 1, 3, padding=1) if cfg.bidirectional else None

    def p_hat(self, steps: int, dtype=torch.float32) -> torch.Tensor:
        """Linear map of p = 1..P: decreasing, in (0, 1) ('convex') or (-1, 1) ('paper')."""
        p = torch.arange(1, steps + 1, dtype=dtype)
        unit = 1.0 - p / (steps + 1)
        return unit if self.cfg.coefficient == "convex" else 2.0 * unit - 1.0

    def coefficients(self, f_fwd: torch.Tensor, f_bwd_aligned: torch.Tensor) -> torch.Tensor:
        """c_p (B, P) from forward and time-aligned backward features (B, D, P)."""
        assert self.composer is not None
        learned = torch.sigmoid(self.composer(torch.cat([f_fwd, f_bwd_aligned], dim=1)))[:, 0]
        p_hat = self.p_hat(f_fwd.shape[-1], f_fwd.dtype)[None]
        if self.cfg.coefficient == "convex":
            return 0.9 * p_hat + 0.1 * learned
        return p_hat + 0.1 * learned

    def forward(self, before: torch.Tensor, after: torch.Tensor, steps: int) -> dict[str, torch.Tensor]:
        """before, after: (B, 63, 5) normalised states around the gap -> dict with
        'states' (B, 63, steps), plus 'forward', 'backward', 'coefficients' where they exist."""
        f_before, f_after = self.encoder(before), self.encoder(after)
        f_fwd = self.forward_predictor.rollout(f_before, f_after, steps)
        out = {"forward": self.decoder(f_fwd)}
        if self.backward_predictor is None:
            out["states"] = out["forward"]
            return out
        # the backward predictor runs on reversed time: its past is `after` reversed
        f_bwd = self.backward_predictor.rollout(f_after.flip(-1), f_before.flip(-1), steps).flip(-1)
        c = self.coefficients(f_fwd, f_bwd)
        blended = c[:, None] * f_fwd + (1.0 - c[:, None]) * f_bwd
        out.update(states=self.decoder(blended), backward=self.decoder(f_bwd), coefficients=c)
        return out

    def autoencode(self, x: torch.Tensor) -> torch.Tensor:
        """phi_dec(phi_enc(x)) (eq. 2.4)."""
        return self.decoder(self.encoder(x))
