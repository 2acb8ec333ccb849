"""Action-selection methods: one module each, one registry of names (`registry.METHODS`)."""
