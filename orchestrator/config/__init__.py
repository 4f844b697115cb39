"""Layer 1: configuration files (YAML), their references and schemas."""
