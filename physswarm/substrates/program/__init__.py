"""The author's published JavaScript program, run headless on Node.js as a substrate."""
