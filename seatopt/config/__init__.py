"""Configuration files: strict YAML reading, the schema, ``extends`` and config lookup."""
