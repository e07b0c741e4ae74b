"""Study files shipped with the package (`robustness.toml`: the speed-robustness grid of `jsb-npc robustness`)."""
