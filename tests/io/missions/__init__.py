"""The mission tests: building items (build.py) and writing files (formats.py)."""
