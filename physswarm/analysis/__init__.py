"""What runs mean: the paper's claims and their verdicts, the validation battery,
regression suites and baselines, robustness curves, and the published program's twin."""
