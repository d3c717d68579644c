"""The friendly layer: YAML configs (pydantic schema) and their translation to SI objects."""
