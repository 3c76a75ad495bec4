"""Files: YAML read with positions and written back, problems located in files (file:line:col), atomic writes."""
