"""Robot files in their formats: the YAML robot file read into its schema, URDF and MJCF written from a Robot."""
