"""The published program's twin: run T. Ishida's browser program headless, for comparison."""
