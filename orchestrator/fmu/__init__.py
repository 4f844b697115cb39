"""Layer 2: one FMU on disk — its variable table, code generation, build, validation and loading."""
