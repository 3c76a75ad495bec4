"""The file schemas: robot, scenario and sweep files as strict pydantic models, with their bounds and JSON Schema."""
