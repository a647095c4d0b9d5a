"""File formats: field validators, JSON reading, grasp/task/polygon formats, schemas, atomic files."""
