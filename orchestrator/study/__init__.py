"""Layer 7: whole runs and studies — run a config, write its result folder."""
