"""The eight agents of SPEC §5: what each senses, what rewards it, and their lookup tables."""
