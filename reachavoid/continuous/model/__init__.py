"""The robots' game's model: the scenario, its arena, geometry and the sound finite abstraction."""
