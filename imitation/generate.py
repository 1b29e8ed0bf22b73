"""`python -m imitation.generate`: COSMO's generation with a physics check of every reference.

    python -m imitation.generate --start CLIP:FRAME --end CLIP:FRAME --refs 3 --seed 0 \
        --tracker models/tracker --candidates 64 --out generated.npz

Takes every option of `python -m cosmo.generate`. Each reference is drawn again (its window, jitter
and style donor), up to --candidates times, until the tracker, rolled out from frame 0 on the
cleaned-up and retargeted composition, tracks it to that reference's end (the last: to the clip's
end) without falling (imitation.judge). The first draw that passes is kept, so a clip whose plain
draw passes is unchanged; the record is in the clip's meta["physics_check"]. Tracking figures of a
clip chosen this way are not independent of that tracker: judge it with another.

The layering: cosmo composes and offers the check as a protocol (cosmo.generate.CompositionCheck);
this module, above cosmo, sim and imitation, implements it with a tracker.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cosmo.cli import cli_main, deprecated_alias
from cosmo.compose import Composition, State
from cosmo.data.clip import Clip, save_clip
from cosmo.dataclass_cli import add_arguments, from_namespace
from cosmo.errors import ConfigError
from cosmo.generate import GenerateConfig, finish, generate, parse_command_line, summary
from cosmo.generate import parser as generate_parser
from cosmo.methods import method
from imitation.judge import TrackerJudge
from imitation.pinned import PinnedStatistics


@dataclass(frozen=True)
class CheckConfig:
    """How each reference is checked (each field is a `python -m imitation.generate` option)."""

    tracker: Path = Path("models/tracker")
    """The tracking policy's run folder that judges each draw."""
    candidates: int = 16
    """The most draws of each reference, each time it is drawn."""
    backtracks: int = 3
    """How many times in all an accepted reference may be given up and drawn again because no draw of the
    next one passes (the accepted one's end may be what no next draw can follow). Each costs up to
    --candidates draws more; 0: never."""
    perturbed_rollouts: int = 0
    """Rollouts per verdict from frame-0 states perturbed by --start-velocity-noise-radps, besides the exact
    one; a draw passes only when every rollout does. 0: the exact rollout alone."""
    start_velocity_noise_radps: float = 0.02
    """With --perturbed-rollouts: the standard deviation of the hinge-velocity perturbation (rad/s)."""

    def __post_init__(self) -> None:
        if self.candidates < 1:
            raise ConfigError(f"--candidates must be >= 1, got {self.candidates}")
        if self.backtracks < 0:
            raise ConfigError(f"--backtracks must be >= 0, got {self.backtracks}")
        if self.perturbed_rollouts < 0:
            raise ConfigError(f"--perturbed-rollouts must be >= 0, got {self.perturbed_rollouts}")
        if self.perturbed_rollouts > 0 and not self.start_velocity_noise_radps > 0:
            raise ConfigError(f"--start-velocity-noise-radps must be > 0 with --perturbed-rollouts, got {self.start_velocity_noise_radps}")


class PhysicsCheck:
    """cosmo.generate.CompositionCheck by a tracker: a composition cleaned up as the variant finishes it
    (cosmo.generate.finish), then the tracker's verdict on it (retargeting on the fly). The clip-wide
    statistics of the clean-up, the contact labels and the retargeting are those of the first
    composition judged (imitation.pinned), so that a later reference drawn again does not move the
    frames already accepted."""

    def __init__(self, judge, config: CheckConfig, args: GenerateConfig, start: State):
        self.judge, self.config, self.args, self.start = judge, config, args, start
        self.candidates, self.backtracks = judge.candidates, config.backtracks
        self.pinned: PinnedStatistics | None = None

    def finished_clip(self, positions: np.ndarray, meta: dict) -> Clip:
        """A composition's positions and meta cleaned up and made a clip with the pinned statistics
        (those of this one when none are yet)."""
        foot_lock = None if self.pinned is None else self.pinned.foot_lock
        cleaned, meta = finish(positions, meta, self.args, self.start, positions[-1], foot_lock)
        if self.pinned is None:
            self.pinned = PinnedStatistics.of(cleaned, meta.get("cleanup"))
        return self.pinned.clip(cleaned, meta, self.args.method)

    def __call__(self, composition: Composition, until_frame: int) -> dict:
        return self.judge.verdict(self.finished_clip(composition.positions, composition.meta), until_frame).as_dict()

    def record(self) -> dict:
        c = self.config
        return {"tracker": str(c.tracker), "perturbed": {"rollouts": c.perturbed_rollouts, "noise_radps": c.start_velocity_noise_radps},
                "pinned_statistics": None if self.pinned is None else self.pinned.to_dict()}


def load_judge(config: CheckConfig) -> TrackerJudge:
    """The tracker that gives the verdicts (loads torch and MuJoCo)."""
    return TrackerJudge(config.tracker, config.candidates, config.perturbed_rollouts, config.start_velocity_noise_radps)


def generate_checked(args: GenerateConfig, check: CheckConfig) -> Clip:
    """cosmo.generate.generate with every reference checked by `check.tracker` (module docstring)."""
    if method(args.method).kind == "parametric":
        raise ConfigError(f"a physics check draws references again; the {args.method} retrieves none")
    judge = load_judge(check)
    return generate(args, lambda resolved, start: PhysicsCheck(judge, check, resolved, start))


def parser() -> argparse.ArgumentParser:
    p = generate_parser()
    p.prog, p.description = "python -m imitation.generate", __doc__
    add_arguments(p, CheckConfig, group=False, bool_defaults=False)
    for old, new in (("--physics-check", "--tracker"), ("--check-perturbed", "--perturbed-rollouts"),
                     ("--check-noise-radps", "--start-velocity-noise-radps")):  # cosmo.generate's until the check moved here
        deprecated_alias(p, old, new)
    return p


@cli_main
def main(argv: list[str] | None = None) -> int:
    ns = parse_command_line(parser(), argv)
    check = from_namespace(CheckConfig, ns, "imitation.generate")
    config = from_namespace(GenerateConfig, ns, "imitation.generate")
    clip = generate_checked(config, check)
    save_clip(ns.out, clip)
    record = clip.meta["physics_check"]
    print(summary(ns.out, clip) + f"; physics check {'passed' if record['passed'] else 'failed'} ({sum(r['draws'] for r in record['references'])} draws)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
