"""Clean-up of composed motion: what makes COSMO's output obey the body and the ground.

COSMO's pieces (bank references re-styled by the local network, gaps filled by the global
network) come out as joint positions with stretching bones, drifting planted feet and pops where
pieces meet. `clean_up` fixes each, in this order, each part switchable (CleanupConfig) so that
generation_quality can measure them by ablation:

  0. warp: every transition turned and shifted, blended across it, so that it meets the pieces
     either side (cosmo.cleanup.warp): the global network can miss its goal's heading by 80 deg;
  1. smooth: a zero-phase low-pass against the local network's frame-to-frame jitter
     (cosmo.cleanup.smoothing);
  2. seams: inertialization at every junction between pieces, into the transition beside it
     (cosmo.cleanup.seams);
  3. bones: every frame projected onto one skeleton (cosmo.cleanup.bones);
  4. feet: planted ankles and toes held, nothing below the floor, the legs re-solved by two-bone
     IK (cosmo.cleanup.foot_lock);
  5. smooth again (when 1 is on), which rounds off the locks' blends and leaves held feet held.

The improved variant also re-styles each reference by residual (ComposeConfig.style_transfer):
the recorded reference plus the style's change, so that the network's reconstruction error does
not reach the output.

The first and last frames (s_0 and s_L) are never moved.
"""

from cosmo.cleanup.pipeline import CleanupConfig, clean_up

__all__ = ["CleanupConfig", "clean_up"]
