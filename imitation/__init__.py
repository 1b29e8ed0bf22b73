"""DeepMimic-style tracking of clips by the MuJoCo humanoid: environment, PPO training, evaluation.

Importing the package registers the environment ``imitation/Tracking-v0``
(entry point imitation.env:TrackingEnv; kwargs clip_path=, config=EnvConfig(...)).
"""

import gymnasium

ENV_ID = "imitation/Tracking-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="imitation.env:TrackingEnv")
