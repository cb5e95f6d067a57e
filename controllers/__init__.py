"""Module programs: controllers that see only a module's local face view."""
