"""wig-gym: Gymnasium environments for the longitudinal flight of a WIG vehicle.

Importing the package registers the environments ``WIGHeight-v0``, ``WIGFlare-v0`` and
``WIGThrustAltitude-v0`` (single: ``gymnasium.make``; native batched:
``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``). The env modules
themselves are imported lazily, on first ``make``.
"""

from gymnasium.envs.registration import register, registry

__version__ = "0.3.0"

_ENVS = {
    "WIGHeight-v0": ("WIGHeightEnv", "WIGHeightVectorEnv"),
    "WIGFlare-v0": ("WIGFlareEnv", "WIGFlareVectorEnv"),
    "WIGThrustAltitude-v0": ("WIGThrustAltitudeEnv", "WIGThrustAltitudeVectorEnv"),
}

for _id, (_single, _vector) in _ENVS.items():
    if _id not in registry:
        # No max_episode_steps: the envs truncate themselves (episode_steps, default
        # 600 = 60 s), so that single and vector envs share one time limit. make()'s
        # max_episode_steps=N is mapped to episode_steps=N (wig_gym.envs.time_limit; not
        # through additional_wrappers, which make_vec's vector_entry_point mode refuses).
        register(
            id=_id,
            entry_point=f"wig_gym.envs.single:{_single}",
            vector_entry_point=f"wig_gym.envs.vector:{_vector}",
        )
