"""The run store: run directories and their files, what produced each run (provenance), sweep stores."""
